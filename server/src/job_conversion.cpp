#include "isocorr/server/job_conversion.h"

#include <cmath>

#include "isocorr/server/status_mapping.h"

namespace isocorr::server {

Result<MatchOptions> to_match_options(const v1::JobOptions& o, std::size_t max_samples) {
  MatchOptions m;
  m.samples = o.samples() == 0 ? 100 : o.samples();
  if (m.samples > max_samples) {
    return Error{ErrorCode::kResourceExhausted, "samples " + std::to_string(m.samples) +
                                                    " is above the server's limit of " + std::to_string(max_samples)};
  }
  m.seed = o.seed() == 0 ? 1 : o.seed();
  m.adaptive = o.has_adaptive_sampling() ? o.adaptive_sampling() : true;
  m.ga.max_generations = o.max_generations();  // 0: ga_generations' choice
  m.landmarks_only = o.landmarks_only();
  if (m.landmarks_only) m.adaptive = false;
  m.outlier_factor = o.outlier_factor();
  switch (o.geodesics()) {
    case v1::GEODESICS_UNSPECIFIED:
    case v1::GEODESICS_HYBRID: m.geodesics = GeodesicMethod::kHybrid; break;
    case v1::GEODESICS_DIJKSTRA: m.geodesics = GeodesicMethod::kDijkstra; break;
    case v1::GEODESICS_HEAT: m.geodesics = GeodesicMethod::kHeat; break;
    default: return invalid_argument("geodesics " + std::to_string(static_cast<int>(o.geodesics())) + " is unknown");
  }
  switch (o.distance_scale()) {
    case v1::DISTANCE_SCALE_UNSPECIFIED:
    case v1::DISTANCE_SCALE_AREA: m.distance_scale = DistanceScale::kArea; break;
    case v1::DISTANCE_SCALE_DIAMETER: m.distance_scale = DistanceScale::kDiameter; break;
    default:
      return invalid_argument("distance_scale " + std::to_string(static_cast<int>(o.distance_scale())) +
                              " is unknown");
  }
  switch (o.partial()) {
    case v1::PARTIAL_MODE_UNSPECIFIED:
    case v1::PARTIAL_MODE_AUTO: m.partial = PartialMode::kAuto; break;
    case v1::PARTIAL_MODE_ON: m.partial = PartialMode::kOn; break;
    case v1::PARTIAL_MODE_OFF: m.partial = PartialMode::kOff; break;
    default: return invalid_argument("partial " + std::to_string(static_cast<int>(o.partial())) + " is unknown");
  }
  if (o.restarts() != 0) m.restarts = o.restarts();
  if (!(o.deadline_seconds() >= 0) || !std::isfinite(o.deadline_seconds())) {
    return invalid_argument("deadline_seconds must be a non-negative number");
  }
  m.threads = 1;  // one job per worker; the workers are the parallelism
  if (Status s = validate_options(m); !s) return s.error();
  return m;
}

namespace {

v1::JobOptions to_proto_options(const JobSpec& spec) {
  const MatchOptions& m = spec.options;
  v1::JobOptions o;
  o.set_samples(static_cast<std::uint32_t>(m.samples));
  o.set_seed(m.seed);
  o.set_adaptive_sampling(m.adaptive);
  o.set_max_generations(m.ga.max_generations);
  o.set_priority(static_cast<std::int32_t>(spec.priority));
  o.set_deadline_seconds(spec.deadline_seconds);
  o.set_landmarks_only(m.landmarks_only);
  o.set_outlier_factor(m.outlier_factor);
  o.set_geodesics(m.geodesics == GeodesicMethod::kDijkstra ? v1::GEODESICS_DIJKSTRA
                  : m.geodesics == GeodesicMethod::kHeat   ? v1::GEODESICS_HEAT
                                                           : v1::GEODESICS_HYBRID);
  o.set_distance_scale(m.distance_scale == DistanceScale::kDiameter ? v1::DISTANCE_SCALE_DIAMETER
                                                                     : v1::DISTANCE_SCALE_AREA);
  o.set_dense(spec.dense);
  o.set_partial(m.partial == PartialMode::kOn    ? v1::PARTIAL_MODE_ON
                : m.partial == PartialMode::kOff ? v1::PARTIAL_MODE_OFF
                                                 : v1::PARTIAL_MODE_AUTO);
  o.set_restarts(m.restarts);
  return o;
}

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

void write_shape_input(const ShapeInput& in, v1::ShapeInput& out) {
  switch (in.kind) {
    case ShapeInput::Kind::kMeshId: out.set_mesh_id(in.mesh_id); break;
    case ShapeInput::Kind::kInlineMesh:
      out.mutable_inline_mesh()->set_format(server::to_proto(in.inline_format));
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
  auto options = to_match_options(request.options(), max_samples);
  if (!options) return options.error();
  JobSpec spec;
  spec.options = std::move(*options);
  spec.priority = request.options().priority();
  spec.deadline_seconds = request.options().deadline_seconds();
  spec.dense = request.options().dense();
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
  *out.mutable_options() = to_proto_options(spec);
  return out;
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

const char* job_state_name(JobState state) { return v1::JobState_Name(to_proto(state)).c_str(); }

v1::Job to_proto(const JobSnapshot& job) {
  v1::Job out;
  out.set_job_id(job.id);
  out.set_state(to_proto(job.state));
  if (job.spec) *out.mutable_options() = to_proto_options(*job.spec);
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
    out.mutable_error()->set_code(static_cast<int>(to_grpc_code(job.error->code)));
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
  if (job.has_error()) out.error = Error{from_grpc_code(job.error().code()), job.error().message()};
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

}  // namespace isocorr::server
