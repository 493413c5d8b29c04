#include "isocorr/jobs/job_conversion.h"

#include <cmath>

#include "isocorr/options_conversion.h"

namespace isocorr::jobs {
namespace {

// The numbers a stored job's error code has: gRPC's status codes, as the service reports them
// (rows written by older daemons hold these very numbers; status_mapping.h agrees, tested).
constexpr struct {
  ErrorCode code;
  int stored;
} kStoredErrorCodes[] = {
    {ErrorCode::kCancelled, 1},          {ErrorCode::kInvalidArgument, 3}, {ErrorCode::kDeadlineExceeded, 4},
    {ErrorCode::kNotFound, 5},           {ErrorCode::kResourceExhausted, 8}, {ErrorCode::kInternal, 13},
    {ErrorCode::kUnavailable, 14},       {ErrorCode::kUnauthenticated, 16}, {ErrorCode::kIo, 13},
};

Result<ShapeInput> to_shape_input(const v1::ShapeInput& in, const char* side) {
  ShapeInput out;
  switch (in.kind_case()) {
    case v1::ShapeInput::kMeshId:
      out.kind = ShapeInput::Kind::kMeshId;
      out.mesh_id = in.mesh_id();
      return out;
    case v1::ShapeInput::kInlineMesh: {
      auto format = to_mesh_format(in.inline_mesh().format());
      if (!format) return Error{format.error().code, std::string(side) + ": " + format.error().message};
      out.kind = ShapeInput::Kind::kInlineMesh;
      out.inline_bytes = in.inline_mesh().data();
      out.inline_format = *format;
      return out;
    }
    case v1::ShapeInput::kGeodesics:
      out.kind = ShapeInput::Kind::kGeodesics;
      out.geodesics.sample_vertices.assign(in.geodesics().sample_vertices().begin(),
                                           in.geodesics().sample_vertices().end());
      out.geodesics.distances.assign(in.geodesics().distances().begin(), in.geodesics().distances().end());
      out.geodesics.diameter = in.geodesics().diameter();
      return out;
    default:
      return invalid_argument(std::string(side) + " is missing (a mesh id, an inline mesh or a geodesic matrix)");
  }
}

v1::JobOptions options_of(const JobSpec& spec) {
  return isocorr::to_proto(spec.options, {.priority = static_cast<std::int32_t>(spec.priority),
                                 .deadline_seconds = spec.deadline_seconds,
                                 .dense = spec.dense});
}

void write_shape_input(const ShapeInput& in, v1::ShapeInput& out) {
  switch (in.kind) {
    case ShapeInput::Kind::kMeshId: out.set_mesh_id(in.mesh_id); break;
    case ShapeInput::Kind::kInlineMesh:
      out.mutable_inline_mesh()->set_format(jobs::to_proto(in.inline_format));
      out.mutable_inline_mesh()->set_data(in.inline_bytes);
      break;
    case ShapeInput::Kind::kGeodesics: {
      auto* m = out.mutable_geodesics();
      for (const std::uint32_t v : in.geodesics.sample_vertices) m->add_sample_vertices(v);
      for (const double d : in.geodesics.distances) m->add_distances(static_cast<float>(d));
      m->set_diameter(in.geodesics.diameter);
      break;
    }
  }
}

}  // namespace

Result<JobSpec> to_job_spec(const v1::SubmitJobRequest& request, std::size_t max_samples) {
  auto options = to_match_options(request.options());
  if (!options) return options.error();
  if (options->samples > max_samples) {
    return Error{ErrorCode::kResourceExhausted, "samples " + std::to_string(options->samples) +
                                                    " is above the server's limit of " + std::to_string(max_samples)};
  }
  const JobSettings job = to_job_settings(request.options());
  if (!(job.deadline_seconds >= 0) || !std::isfinite(job.deadline_seconds)) {
    return invalid_argument("deadline_seconds must be a non-negative number");
  }
  options->threads = 1;  // one job per worker; the workers are the parallelism
  if (Status s = validate_options(*options); !s) return s.error();
  JobSpec spec;
  spec.options = std::move(*options);
  spec.priority = job.priority;
  spec.deadline_seconds = job.deadline_seconds;
  spec.dense = job.dense;
  if (spec.dense && spec.options.landmarks_only) {
    return invalid_argument("dense needs the whole map; landmarks_only gives only a few matches");
  }
  auto source = to_shape_input(request.source(), "source");
  if (!source) return source.error();
  auto target = to_shape_input(request.target(), "target");
  if (!target) return target.error();
  spec.source = std::move(*source);
  spec.target = std::move(*target);
  return spec;
}

v1::SubmitJobRequest to_proto(const JobSpec& spec) {
  v1::SubmitJobRequest out;
  write_shape_input(spec.source, *out.mutable_source());
  write_shape_input(spec.target, *out.mutable_target());
  *out.mutable_options() = options_of(spec);
  return out;
}

int to_stored_error_code(ErrorCode code) {
  for (const auto& entry : kStoredErrorCodes) {
    if (entry.code == code) return entry.stored;
  }
  return 13;  // kInternal's
}

ErrorCode from_stored_error_code(int stored) {
  // kIo shares kInternal's number: the first entry with the number wins (kInternal).
  for (const auto& entry : kStoredErrorCodes) {
    if (entry.stored == stored) return entry.code;
  }
  return ErrorCode::kInternal;
}

v1::JobState to_proto(JobState state) {
  switch (state) {
    case JobState::kQueued: return v1::JOB_STATE_QUEUED;
    case JobState::kRunning: return v1::JOB_STATE_RUNNING;
    case JobState::kSucceeded: return v1::JOB_STATE_SUCCEEDED;
    case JobState::kFailed: return v1::JOB_STATE_FAILED;
    case JobState::kCancelled: return v1::JOB_STATE_CANCELLED;
  }
  return v1::JOB_STATE_UNSPECIFIED;
}

JobState from_proto(v1::JobState state) {
  switch (state) {
    case v1::JOB_STATE_RUNNING: return JobState::kRunning;
    case v1::JOB_STATE_SUCCEEDED: return JobState::kSucceeded;
    case v1::JOB_STATE_FAILED: return JobState::kFailed;
    case v1::JOB_STATE_CANCELLED: return JobState::kCancelled;
    default: return JobState::kQueued;
  }
}

v1::Job to_proto(const JobSnapshot& job) {
  v1::Job out;
  out.set_job_id(job.id);
  out.set_state(to_proto(job.state));
  if (job.spec) *out.mutable_options() = options_of(*job.spec);
  out.set_queue_position(job.queue_position);
  out.set_submitted_unix(job.submitted_unix);
  out.set_started_unix(job.started_unix);
  out.set_finished_unix(job.finished_unix);
  if (job.result) {
    *out.mutable_result() = isocorr::to_proto(*job.result);
    out.mutable_result()->mutable_times()->set_geodesics_cached(job.geodesics_cached);
    for (const std::int32_t v : job.dense_map) out.mutable_result()->add_dense_target_vertices(v);
  }
  if (job.error) {
    out.mutable_error()->set_code(to_stored_error_code(job.error->code));
    out.mutable_error()->set_message(job.error->message);
  }
  out.set_source_description(job.source_description);
  out.set_target_description(job.target_description);
  out.set_owner(job.owner);
  return out;
}

Result<JobSnapshot> from_proto(const v1::Job& job, std::shared_ptr<const JobSpec> spec) {
  if (job.state() == v1::JOB_STATE_UNSPECIFIED || !v1::JobState_IsValid(job.state())) {
    return invalid_argument("job " + job.job_id() + " has no valid state");
  }
  JobSnapshot out;
  out.id = job.job_id();
  out.spec = std::move(spec);
  out.state = from_proto(job.state());
  out.owner = job.owner();
  out.source_description = job.source_description();
  out.target_description = job.target_description();
  out.submitted_unix = job.submitted_unix();
  out.started_unix = job.started_unix();
  out.finished_unix = job.finished_unix();
  out.queue_position = job.queue_position();
  if (job.has_result()) {
    out.result = isocorr::from_proto(job.result());
    out.geodesics_cached = job.result().times().geodesics_cached();
    out.dense_map.assign(job.result().dense_target_vertices().begin(), job.result().dense_target_vertices().end());
  }
  if (job.has_error()) out.error = Error{from_stored_error_code(job.error().code()), job.error().message()};
  return out;
}

v1::JobEvent to_proto(const JobEvent& event, const std::string& job_id) {
  v1::JobEvent e;
  e.set_job_id(job_id);
  e.set_sequence(event.sequence);
  e.set_time_unix(event.time_unix);
  struct Visitor {
    v1::JobEvent& e;
    void operator()(const QueuedEvent& q) const { e.mutable_queued()->set_position(q.position); }
    void operator()(const PhaseStartedEvent& p) const { e.mutable_phase_started()->set_phase(to_proto(p.phase)); }
    void operator()(const PhaseFinishedEvent& p) const {
      auto* f = e.mutable_phase_finished();
      f->set_phase(to_proto(p.phase));
      f->set_seconds(p.seconds);
      f->set_cached(p.cached);
    }
    void operator()(const GenerationEvent& g) const {
      auto* out = e.mutable_generation();
      out->set_generation(g.stats.generation);
      out->set_best_fitness(g.stats.best_fitness);
      out->set_best_d_iso(g.stats.best_d_iso);
      out->set_mean_fitness(g.stats.mean_fitness);
      out->set_elapsed_seconds(g.stats.elapsed_seconds);
      out->set_phase(to_proto(g.phase));
    }
    void operator()(const AdaptiveSamplingStats& s) const {
      auto* a = e.mutable_adaptive_iteration();
      a->set_iteration(s.iteration);
      a->set_moved(s.moved);
      a->set_energy(s.energy);
      a->set_d_iso(s.d_iso);
      a->set_elapsed_seconds(s.elapsed_seconds);
    }
    void operator()(const BijectionChoiceStats& s) const {
      auto* b = e.mutable_bijection_chosen();
      b->set_extremity_matches(static_cast<std::uint32_t>(s.extremity_matches));
      b->set_alternatives(static_cast<std::uint32_t>(s.alternatives));
      b->set_finalists(static_cast<std::uint32_t>(s.finalists));
      b->set_chosen(static_cast<std::uint32_t>(s.chosen));
      b->set_orientation(s.orientation);
      b->set_runner_up_gap(s.runner_up_gap);
      b->set_ambiguous(s.ambiguous);
    }
    void operator()(const FinishedEvent& f) const { *e.mutable_finished() = to_proto(f.job); }
  };
  std::visit(Visitor{e}, event.body);
  return e;
}

Result<JobEvent> from_proto(const v1::JobEvent& e, std::shared_ptr<const JobSpec> spec) {
  JobEvent out;
  out.sequence = e.sequence();
  out.time_unix = e.time_unix();
  switch (e.event_case()) {
    case v1::JobEvent::kQueued: out.body = QueuedEvent{e.queued().position()}; break;
    case v1::JobEvent::kPhaseStarted: out.body = PhaseStartedEvent{from_proto(e.phase_started().phase())}; break;
    case v1::JobEvent::kPhaseFinished:
      out.body = PhaseFinishedEvent{from_proto(e.phase_finished().phase()), e.phase_finished().seconds(),
                                    e.phase_finished().cached()};
      break;
    case v1::JobEvent::kGeneration: {
      const auto& g = e.generation();
      GenerationEvent body;
      body.phase = from_proto(g.phase());
      body.stats.generation = g.generation();
      body.stats.best_fitness = g.best_fitness();
      body.stats.best_d_iso = g.best_d_iso();
      body.stats.mean_fitness = g.mean_fitness();
      body.stats.elapsed_seconds = g.elapsed_seconds();
      out.body = body;
      break;
    }
    case v1::JobEvent::kAdaptiveIteration: {
      const auto& a = e.adaptive_iteration();
      out.body = AdaptiveSamplingStats{a.iteration(), a.moved(), a.energy(), a.d_iso(), a.elapsed_seconds()};
      break;
    }
    case v1::JobEvent::kBijectionChosen: {
      const auto& b = e.bijection_chosen();
      out.body = BijectionChoiceStats{b.extremity_matches(), b.alternatives(), b.finalists(), b.chosen(),
                                      b.orientation(),       b.runner_up_gap(), b.ambiguous()};
      break;
    }
    case v1::JobEvent::kFinished: {
      auto job = from_proto(e.finished(), std::move(spec));
      if (!job) return job.error();
      out.body = FinishedEvent{std::move(*job)};
      break;
    }
    default: return invalid_argument("a stored job event of no known kind");
  }
  return out;
}

Phase from_proto(v1::Phase phase) {
  switch (phase) {
    case v1::PHASE_GEODESICS: return Phase::kGeodesics;
    case v1::PHASE_INITIAL_BIJECTION: return Phase::kInitialBijection;
    case v1::PHASE_GENETIC_ALGORITHM: return Phase::kGeneticAlgorithm;
    case v1::PHASE_ADAPTIVE_SAMPLING: return Phase::kAdaptiveSampling;
    default: return Phase::kLoading;
  }
}

Result<MeshFormat> to_mesh_format(v1::MeshFormat format) {
  switch (format) {
    case v1::MESH_FORMAT_OFF: return MeshFormat::kOff;
    case v1::MESH_FORMAT_OBJ: return MeshFormat::kObj;
    case v1::MESH_FORMAT_PLY: return MeshFormat::kPly;
    case v1::MESH_FORMAT_STL: return MeshFormat::kStl;
    default: return invalid_argument("mesh format missing or unknown (expected OFF, OBJ, PLY or STL)");
  }
}

v1::MeshFormat to_proto(MeshFormat format) {
  switch (format) {
    case MeshFormat::kOff: return v1::MESH_FORMAT_OFF;
    case MeshFormat::kObj: return v1::MESH_FORMAT_OBJ;
    case MeshFormat::kPly: return v1::MESH_FORMAT_PLY;
    case MeshFormat::kStl: return v1::MESH_FORMAT_STL;
  }
  return v1::MESH_FORMAT_UNSPECIFIED;
}

v1::Phase to_proto(Phase phase) {
  switch (phase) {
    case Phase::kLoading: return v1::PHASE_LOADING;
    case Phase::kGeodesics: return v1::PHASE_GEODESICS;
    case Phase::kInitialBijection: return v1::PHASE_INITIAL_BIJECTION;
    case Phase::kGeneticAlgorithm: return v1::PHASE_GENETIC_ALGORITHM;
    case Phase::kAdaptiveSampling: return v1::PHASE_ADAPTIVE_SAMPLING;
  }
  return v1::PHASE_UNSPECIFIED;
}

}  // namespace isocorr::jobs
