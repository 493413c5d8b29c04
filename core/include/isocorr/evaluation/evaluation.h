// Evaluation of a sparse map as in the paper (Sec. 7.2): D_iso (Eq. 1-2) over the final map,
// D_grd (Eq. 6) against a ground truth, the share of matches with error above 0.1 (a
// left-right flip shows up there, never in D_iso) and the error-fraction curve. Distances are
// normalised by each mesh's reference diameter, as ../shared/evaluator does.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "isocorr/geodesics/geodesics.h"
#include "isocorr/mesh/edge_graph.h"
#include "isocorr/mesh/mesh.h"
#include "isocorr/util/status.h"

namespace isocorr {

// Dense ground truth: target vertex of each source vertex, -1 where unknown.
struct GroundTruth {
  std::vector<std::int64_t> target_of_source;
  std::string description;
};

// Identity on vertex ids (source i <-> target i).
GroundTruth identity_ground_truth(std::size_t n_vertices);

// A file with one target id per line for each source vertex (line k: source vertex k;
// negative: unknown; '#' comments and blank lines ignored). Fails with kInvalidArgument when
// the line count is not n_source or an id is >= n_target, naming the line.
Result<GroundTruth> read_ground_truth(const std::filesystem::path& path, std::size_t n_source,
                                      std::size_t n_target);

// A pairs file: one "source_vertex target_vertex" line per match (0-based; '#' comments and
// blank lines allowed; extra columns ignored).
struct VertexPairs {
  std::vector<std::uint32_t> source, target;
};
Result<VertexPairs> read_pairs(const std::filesystem::path& path);
Status write_pairs(const std::filesystem::path& path, const VertexPairs& pairs,
                   const std::vector<std::string>& header_comments);

// Thresholds of the error-fraction curve: 0, 0.0025, ..., 0.25 (101 values).
std::vector<double> error_curve_thresholds();
inline constexpr double kFlipErrorThreshold = 0.1;

struct MapEvaluation {
  std::size_t n_matches = 0;
  std::vector<double> d_iso;   // per match (Eq. 2 with phi' = all other matches)
  double D_iso = 0;            // Eq. 1
  bool is_bijection = false;
  bool has_ground_truth = false;
  std::vector<double> errors;  // per match normalised GT error; NaN where unknown
  std::size_t n_gt_known = 0;
  double D_grd = 0;            // Eq. 6 over the matches with known GT
  double frac_err_above_0_1 = 0;
  std::vector<double> curve;   // fraction of known errors <= each threshold
};

// Evaluates with rows already at hand: source_rows.row(k) is the row of source[k], and
// target_rows.row(k) the row of target[k] (raw, mesh units); diameters normalise.
// Unreachable distances count as 1 (the maximum). O(n^2 + n |GT images|).
MapEvaluation evaluate_map(const VertexPairs& pairs, const GeodesicRows& source_rows,
                           double source_diameter, const GeodesicRows& target_rows,
                           double target_diameter, const GroundTruth* gt);

// What a caller already holds of one mesh's edge paths, so that evaluate_map_on_meshes need
// not compute it again (a prepared shape's graph and sample rows). Each member is optional
// (null: computed). `graph`: EdgeGraph::build of that very mesh. `rows`: row k is the edge-path
// row (Dijkstra, geodesics.h) of that side's k-th pair vertex on that mesh, raw.
struct EdgePathsAtHand {
  const EdgeGraph* graph = nullptr;
  const GeodesicRows* rows = nullptr;
};

// Evaluates a map between two meshes from scratch: computes each mesh's reference diameter
// and the rows of the matched vertices (Dijkstra, over `threads` threads), except what a side's
// EdgePathsAtHand holds (the same numbers either way: the diameter is always the evaluation's
// own, from kReferenceSamples farthest points). Fails with kInvalidArgument for ids out of range,
// lists of different lengths, or a graph or rows at hand that do not fit (vertex counts, row
// count, a row's source not its pair's vertex).
// O((100 + n) (V + E) log V) per mesh, less the rows and graph at hand.
Result<MapEvaluation> evaluate_map_on_meshes(const TriangleMesh& source, const TriangleMesh& target,
                                             const VertexPairs& pairs, const GroundTruth* gt,
                                             unsigned threads = 0, const EdgePathsAtHand& source_at_hand = {},
                                             const EdgePathsAtHand& target_at_hand = {});

// The floor of a sparse map onto given target samples: the one-to-one assignment of the source
// samples to the target samples (rows of target_sample_rows, raw) minimising the summed
// normalised geodesic distance between each match's target sample and the source sample's
// true image (Hungarian method). Source samples whose truth is unknown are assigned at no
// cost and left out of `D_grd`. Used to judge the GA: any map onto these samples has at least
// this D_grd. O(N^3).
struct OracleMap {
  std::vector<std::uint32_t> target_sample;  // per source sample: index of its target sample
  double D_grd = 0;                          // over the source samples with known truth
  std::size_t n_gt_known = 0;
};
OracleMap best_bijection_onto_samples(std::span<const std::uint32_t> source_sample_vertices,
                                      const GeodesicRows& target_sample_rows, double target_diameter,
                                      const GroundTruth& gt);

}  // namespace isocorr
