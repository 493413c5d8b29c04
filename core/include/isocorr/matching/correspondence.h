// The whole method as free functions: for prepared meshes (the usual path), for sample sets
// given as distance matrices (GA only) and for two meshes in memory, each a thin layer over the
// Matcher (matcher.h), which resolves the space a match runs in and runs its stages.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "isocorr/matching/match_options.h"
#include "isocorr/matching/match_result.h"
#include "isocorr/mesh/mesh.h"
#include "isocorr/util/progress.h"
#include "isocorr/sampling/sample_set.h"
#include "isocorr/sampling/shape_preparation.h"
#include "isocorr/util/status.h"

namespace isocorr {

// Peak memory (bytes) of match_meshes on meshes of these vertex counts, estimated from the
// data structures it builds: per mesh the parse and the mesh, edge graph, normals and areas
// (~800 bytes a vertex) and 4 (max(N, 100) + N) bytes a vertex of distance rows (with the heat
// method's factors another ~1000, under hybrid also its N rows; 4 N bytes a target vertex for the
// rows the re-assignment onto candidates keeps while it tries a round); the GA's two
// generations of P = 10 N permutations (8 P N bytes); the sample matrices; 24 MiB of process.
// O(1); how it compares with measured peak RSS: docs/algorithm.md.
std::size_t estimate_match_bytes(std::size_t source_vertices, std::size_t target_vertices,
                                 const MatchOptions& options);

// The same for a part onto its whole, as the matcher runs it once it has found the part
// (matcher.h): the pair's full match (landmarks of a part come from one), plus the whole prepared
// once more with `whole_samples` samples (its second run, at the part's spacing: up to
// kMaxWholeSamples N, partiality.h), plus, for landmarks, the landmark preparations held while
// the full match runs. An upper bound rather than a fit: measured peaks are 0.6-0.8 of it
// (docs/algorithm.md, Memory estimate). O(1).
std::size_t estimate_part_match_bytes(std::size_t part_vertices, std::size_t whole_vertices,
                                      std::size_t whole_samples, const MatchOptions& options);

// GA (and, when options.adaptive, adaptive sampling) on two prepared shapes. `final_target_rows`
// (optional) receives the geodesic rows of the final target vertices, in match order, for an
// evaluation without further Dijkstra runs. Fails with kInvalidArgument (bad options, sample
// counts differ, a coarse landmarks shape without landmarks_only), kCancelled or
// kDeadlineExceeded. Vertex ids in the result are always the original meshes'.
Result<MatchResult> match_prepared(const PreparedShape& source, const PreparedShape& target,
                                   const MatchOptions& options, ProgressSink* progress = nullptr,
                                   const CancelToken* cancel = nullptr,
                                   GeodesicRows* final_target_rows = nullptr);

// GA only, from sample sets (e.g. cached geodesic matrices). options.adaptive must be false.
Result<MatchResult> match_sample_sets(const SampleSet& source, const SampleSet& target,
                                      const MatchOptions& options, ProgressSink* progress = nullptr,
                                      const CancelToken* cancel = nullptr);

// Prepares both meshes (in parallel) and matches them; reports the geodesics phase.
Result<MatchResult> match_meshes(TriangleMesh source, TriangleMesh target, const MatchOptions& options,
                                 ProgressSink* progress = nullptr, const CancelToken* cancel = nullptr);

// How a mesh is prepared for a match with these options, the one place of the rule: landmarks
// prepare by prepare_landmark_shape (coarse copies of large meshes) and on edge paths under
// kHybrid (its heat part would go unused); otherwise prepare_shape with options.geodesics.
GeodesicMethod preparation_method(const MatchOptions& options);
// What a prepared shape depends on besides the mesh and N ("dijkstra", "hybrid#landmarks", ...):
// a cache of prepared shapes keys them by mesh, N and this. O(1).
std::string preparation_key(const MatchOptions& options);
// Prepares one mesh as match_meshes would for `options` (failures as prepare_shape's).
Result<PreparedShape> prepare_for_match(TriangleMesh mesh, const MatchOptions& options, const CancelToken* cancel);

// Prepares two meshes as prepare_for_match does for `options` (its samples, geodesics and
// landmarks_only), on up to two of its threads, reporting the geodesics phase to `progress`.
// Errors name the side ("source: ...").
Result<std::pair<PreparedShape, PreparedShape>> prepare_pair(TriangleMesh source, TriangleMesh target,
                                                             const MatchOptions& options,
                                                             ProgressSink* progress = nullptr,
                                                             const CancelToken* cancel = nullptr);

}  // namespace isocorr
