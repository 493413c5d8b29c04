#include "isocorr/jobs/job_execution.h"

#include <chrono>
#include <memory>
#include <optional>
#include <string>

#include "isocorr/jobs/event_log.h"
#include "isocorr/matching/correspondence.h"
#include "isocorr/matching/dense_map.h"
#include "isocorr/matching/matcher.h"

namespace isocorr::jobs {
namespace {

using Clock = std::chrono::steady_clock;

// Appends core's progress to a job's event log.
class EventSink final : public ProgressSink {
 public:
  EventSink(JobRecord& record, JobMetrics* metrics) : record_(record), metrics_(metrics) {}
  void phase_started(Phase phase) override { append(record_, PhaseStartedEvent{phase}); }
  void phase_finished(Phase phase, double seconds) override { finished(phase, seconds, false); }
  void finished(Phase phase, double seconds, bool cached) {
    if (metrics_ && !cached) metrics_->phase_finished(phase, seconds);
    append(record_, PhaseFinishedEvent{phase, seconds, cached});
  }
  void generation(Phase phase, const GenerationStats& s) override {
    if (metrics_ && phase == Phase::kGeneticAlgorithm) metrics_->generation();
    append(record_, GenerationEvent{phase, s});
  }
  void adaptive_iteration(const AdaptiveSamplingStats& s) override { append(record_, s); }
  void bijection_chosen(const BijectionChoiceStats& s) override { append(record_, s); }

 private:
  JobRecord& record_;
  JobMetrics* metrics_;
};

// A side of a job, ready to run: a prepared mesh or a sample set from a matrix.
struct ResolvedShape {
  std::shared_ptr<const PreparedShape> prepared;
  std::optional<SampleSet> samples;
  const SampleSet& sample_set() const { return prepared ? prepared->samples : *samples; }
};

}  // namespace

Error stopped_error(const CancelToken& cancel, const std::string& what) {
  return cancel.cancelled() ? Error{ErrorCode::kCancelled, what + " was cancelled"}
                            : Error{ErrorCode::kDeadlineExceeded, what + " passed its deadline"};
}

Result<SampleSet> sample_set_of(const GeodesicMatrix& m, const char* side) {
  std::vector<std::uint32_t> vertices = m.sample_vertices;
  const std::size_t n = vertices.size();
  if (m.distances.size() != n * n) {
    return invalid_argument(std::string(side) + " geodesic matrix: " + std::to_string(m.distances.size()) +
                            " distances for " + std::to_string(n) + " samples (expected " + std::to_string(n * n) + ")");
  }
  auto s = SampleSet::from_matrix(std::move(vertices), m.distances, m.diameter);
  if (!s) return Error{s.error().code, std::string(side) + " geodesic matrix: " + s.error().message};
  return s;
}

Status check_job_memory(const MatchOptions& options, std::size_t source_vertices, std::size_t target_vertices,
                        std::size_t max_job_bytes) {
  const std::size_t bytes = estimate_match_bytes(source_vertices, target_vertices, options);
  if (bytes <= max_job_bytes) return Ok{};
  return Error{ErrorCode::kResourceExhausted,
               "the job would need about " + std::to_string(bytes >> 20) + " MiB (" + std::to_string(source_vertices) +
                   " and " + std::to_string(target_vertices) + " vertices, " + std::to_string(options.samples) +
                   " samples), above the server's per-job limit of " + std::to_string(max_job_bytes >> 20) +
                   " MiB; use fewer samples or smaller meshes"};
}

Result<JobOutcome> execute_job(JobRecord& record, const JobResources& resources) {
  const JobSpec& spec = *record.spec;  // read-only once queued
  const MatchOptions& options = spec.options;
  EventSink sink(record, resources.metrics);

  // Loading and geodesics: from the cache when another job prepared the same mesh.
  ResolvedShape shapes[2];
  const ShapeInput* inputs[2] = {&spec.source, &spec.target};
  double loading = 0, geodesics = 0;
  bool all_cached = true;
  sink.phase_started(Phase::kGeodesics);
  // First what is already known (matrices, cached shapes) and the meshes to prepare, so that
  // the memory estimate is checked with the real sizes before anything big is built.
  std::optional<TriangleMesh> loaded[2];
  std::size_t vertices[2] = {0, 0};
  // Shapes prepared differently (another method, landmarks' coarse copies) are cached apart.
  const auto cache_key = [&](const ShapeInput& in) { return in.mesh_id + "#" + preparation_key(options); };
  for (int k = 0; k < 2; ++k) {
    const ShapeInput& in = *inputs[k];
    if (in.kind == ShapeInput::Kind::kGeodesics) {
      auto s = sample_set_of(in.geodesics, k == 0 ? "source" : "target");
      if (!s) return s.error();
      shapes[k].samples = std::move(*s);
      continue;
    }
    if (auto hit = resources.cache.find(cache_key(in), options.samples)) {
      shapes[k].prepared = std::move(hit);
      continue;
    }
    all_cached = false;
    const auto tl = Clock::now();
    auto mesh = resources.meshes.load(in.mesh_id);
    if (!mesh) return mesh.error();
    loading += std::chrono::duration<double>(Clock::now() - tl).count();
    vertices[k] = mesh->n_vertices();
    loaded[k].emplace(std::move(*mesh));
  }
  if (Status s = check_job_memory(options, vertices[0], vertices[1], resources.max_job_bytes); !s) return s.error();
  for (int k = 0; k < 2; ++k) {
    if (!loaded[k]) continue;
    const auto tg = Clock::now();
    auto prepared = prepare_for_match(std::move(*loaded[k]), options, &record.cancel);
    loaded[k].reset();
    if (!prepared) {
      Error e = prepared.error();
      e.message = std::string(k == 0 ? "source: " : "target: ") + e.message;
      return e;
    }
    geodesics += std::chrono::duration<double>(Clock::now() - tg).count();
    auto shared = std::make_shared<const PreparedShape>(std::move(*prepared));
    resources.cache.insert(cache_key(*inputs[k]), options.samples, shared);
    shapes[k].prepared = std::move(shared);
  }
  sink.finished(Phase::kGeodesics, geodesics, all_cached);
  if (record.cancel.stop_requested()) return stopped_error(record.cancel, "the job");

  JobOutcome out;
  Result<MatchResult> result = Error{ErrorCode::kInternal, "not run"};
  if (shapes[0].prepared && shapes[1].prepared) {
    // A small part's whole, sampled again at the part's spacing (matcher.h), is cached like any
    // prepared shape (under its own sample count) and its preparation obeys the job's cancel.
    MatcherSetup setup;
    setup.cancel = &record.cancel;
    setup.max_bytes = resources.max_job_bytes;  // a part costs more than its vertex counts said
    setup.prepare = [&](const PreparedShape& shape, const MatchOptions& with,
                        const CancelToken* cancel) -> Result<std::shared_ptr<const PreparedShape>> {
      // Keyed by the preparation asked for (`with`): a part's landmarks ask for a full match's.
      const ShapeInput& in = *inputs[&shape == shapes[0].prepared.get() ? 0 : 1];
      const std::string key = in.mesh_id + "#" + preparation_key(with);
      if (auto hit = resources.cache.find(key, with.samples)) return hit;
      auto prepared = prepare_for_match(shape.full_mesh(), with, cancel);
      if (!prepared) return prepared.error();
      auto shared = std::make_shared<const PreparedShape>(std::move(*prepared));
      resources.cache.insert(key, with.samples, shared);
      return shared;
    };
    auto matcher = Matcher::create(*shapes[0].prepared, *shapes[1].prepared, options, setup);
    if (!matcher) return matcher.error();
    if (spec.dense) {
      if (Status s = matcher->dense_supported(); !s) return s.error();
    }
    GeodesicRows final_rows;
    result = matcher->run(&sink, &record.cancel, spec.dense ? &final_rows : nullptr);
    if (result && spec.dense) {
      auto image = dense_map_of_match(matcher->space(), *result, final_rows, false, {.threads = options.threads},
                                      &record.cancel);
      if (!image) return image.error();
      out.dense_map.assign(image->begin(), image->end());
    }
  } else {
    result = match_sample_sets(shapes[0].sample_set(), shapes[1].sample_set(), options, &sink, &record.cancel);
  }
  if (!result) return result.error();
  out.result = std::move(*result);
  out.result.times.add_preparation(loading, geodesics);
  out.geodesics_cached = all_cached;
  return out;
}

}  // namespace isocorr::jobs
