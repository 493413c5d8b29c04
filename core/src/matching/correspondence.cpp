#include "isocorr/matching/correspondence.h"

#include <chrono>
#include <cmath>
#include <numeric>
#include <optional>

#include "isocorr/matching/matcher.h"
#include "isocorr/util/parallel.h"

namespace isocorr {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

}  // namespace

Result<MatchResult> match_sample_sets(const SampleSet& source, const SampleSet& target,
                                      const MatchOptions& options, ProgressSink* progress,
                                      const CancelToken* cancel) {
  auto matcher = Matcher::create(source, target, options);
  if (!matcher) return matcher.error();
  return matcher->run(progress, cancel);
}

Result<MatchResult> match_prepared(const PreparedShape& source, const PreparedShape& target,
                                   const MatchOptions& options, ProgressSink* progress,
                                   const CancelToken* cancel, GeodesicRows* final_target_rows) {
  auto matcher = Matcher::create(source, target, options);
  if (!matcher) return matcher.error();
  return matcher->run(progress, cancel, final_target_rows);
}

namespace {

// What preparing a mesh with n samples holds per vertex (shape_preparation.h).
std::size_t preparation_bytes_per_vertex(std::size_t n, const MatchOptions& options) {
  const std::size_t rows = std::max(n, kReferenceSamples);
  std::size_t per_vertex = 800 + 4 * rows + 4 * n;  // structures, sampling rows, kept rows
  if (options.geodesics != GeodesicMethod::kDijkstra && !options.landmarks_only) {
    per_vertex += 1000;  // the heat method's two Cholesky factors
    if (options.geodesics == GeodesicMethod::kHybrid) per_vertex += 4 * n;  // its rows at the samples
  }
  return per_vertex;
}

}  // namespace

std::size_t estimate_match_bytes(std::size_t source_vertices, std::size_t target_vertices,
                                 const MatchOptions& options) {
  const std::size_t n = options.samples;
  const std::size_t per_vertex = preparation_bytes_per_vertex(n, options);
  // Re-assignment and adaptive sampling keep up to N target rows they computed (the row cache,
  // DistanceSolver::cached) beside the map's own.
  const std::size_t row_cache = options.adaptive && !options.landmarks_only ? target_vertices * 4 * n : 0;
  const std::size_t population = population_size(options.ga, n);
  const std::size_t ga = options.landmarks_only ? 0 : 8 * population * n;
  const std::size_t matrices = 4 * 4 * n * n;  // two sample matrices and the GA's problem copies
  return (source_vertices + target_vertices) * per_vertex + row_cache + ga + matrices + (std::size_t{24} << 20);
}

std::size_t estimate_part_match_bytes(std::size_t part_vertices, std::size_t whole_vertices,
                                      std::size_t whole_samples, const MatchOptions& options) {
  MatchOptions full = options;
  full.landmarks_only = false;
  full.adaptive = true;
  std::size_t bytes = estimate_match_bytes(part_vertices, whole_vertices, full) +
                      whole_vertices * preparation_bytes_per_vertex(std::max(whole_samples, options.samples), full);
  if (options.landmarks_only) {
    bytes += (part_vertices + whole_vertices) * preparation_bytes_per_vertex(options.samples, options);
  }
  return bytes;
}

GeodesicMethod preparation_method(const MatchOptions& options) {
  return options.landmarks_only && options.geodesics == GeodesicMethod::kHybrid ? GeodesicMethod::kDijkstra
                                                                               : options.geodesics;
}

std::string preparation_key(const MatchOptions& options) {
  return std::string(geodesic_method_name(preparation_method(options))) + (options.landmarks_only ? "#landmarks" : "");
}

Result<PreparedShape> prepare_for_match(TriangleMesh mesh, const MatchOptions& options, const CancelToken* cancel) {
  const GeodesicMethod method = preparation_method(options);
  return options.landmarks_only ? prepare_landmark_shape(std::move(mesh), options.samples, cancel, method)
                                : prepare_shape(std::move(mesh), options.samples, cancel, method);
}

Result<std::pair<PreparedShape, PreparedShape>> prepare_pair(TriangleMesh source, TriangleMesh target,
                                                             const MatchOptions& options, ProgressSink* progress,
                                                             const CancelToken* cancel) {
  if (progress) progress->phase_started(Phase::kGeodesics);
  const auto t = Clock::now();
  std::optional<Result<PreparedShape>> prepared[2];
  TriangleMesh* meshes[2] = {&source, &target};
  parallel_for(2, options.threads == 0 ? 2 : std::min(options.threads, 2u), [&](std::size_t b, std::size_t e) {
    for (std::size_t k = b; k < e; ++k) prepared[k].emplace(prepare_for_match(std::move(*meshes[k]), options, cancel));
  });
  for (int k = 0; k < 2; ++k) {
    if (!*prepared[k]) {
      Error e = prepared[k]->error();
      e.message = std::string(k == 0 ? "source: " : "target: ") + e.message;
      return e;
    }
  }
  if (progress) progress->phase_finished(Phase::kGeodesics, since(t));
  return std::make_pair(std::move(prepared[0]->value()), std::move(prepared[1]->value()));
}

Result<MatchResult> match_meshes(TriangleMesh source, TriangleMesh target, const MatchOptions& options,
                                 ProgressSink* progress, const CancelToken* cancel) {
  if (Status s = validate_options(options); !s) return s.error();
  const auto t = Clock::now();
  auto pair = prepare_pair(std::move(source), std::move(target), options, progress, cancel);
  if (!pair) return pair.error();
  const double geodesics = since(t);
  auto result = match_prepared(pair->first, pair->second, options, progress, cancel);
  if (!result) return result.error();
  result->times.geodesics = geodesics;
  result->times.total += geodesics;
  return result;
}

}  // namespace isocorr
