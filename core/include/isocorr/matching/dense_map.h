// Dense correspondence from a sparse one (paper, Fig. 19): every source vertex goes to the
// target vertex whose geodesic distances to the matched target samples are most like its own
// distances to the matched source samples.
#pragma once

#include <cstdint>
#include <vector>

#include "isocorr/mesh/edge_graph.h"
#include "isocorr/geodesics/geodesics.h"
#include "isocorr/util/progress.h"
#include "isocorr/util/status.h"

namespace isocorr {

struct DenseMapOptions {
  std::size_t anchors = 16;  // nearest matched samples whose distances are compared
  std::size_t starts = 2;    // descents started from the images of this many nearest samples
  unsigned threads = 0;      // 0: one per core; the result does not depend on it
};

// source_rows / target_rows: the geodesic rows (raw, mesh units) of the matched source and
// target vertices, row i of both belonging to match i; the diameters normalise them.
// For each source vertex v: with a_i = d_s(v, s_i) / D_s over the `anchors` matches nearest to
// v, cost(w) = sum_i |a_i - d_t(w, t_i) / D_t|; a greedy descent over the target edge graph,
// from the target vertex of each of the `starts` nearest matches, ends at a local minimum, and
// the lowest one is v's image. Vertices that no source row reaches (other components) get -1.
// Fails with kInvalidArgument when the rows do not match in count or size, kCancelled or
// kDeadlineExceeded. O(V_s (N log N + steps x degree x anchors)); no Dijkstra runs.
Result<std::vector<std::int64_t>> dense_map(const GeodesicRows& source_rows, double source_diameter,
                                            const EdgeGraph& target_graph, const GeodesicRows& target_rows,
                                            double target_diameter, const DenseMapOptions& options = {},
                                            const CancelToken* cancel = nullptr);

class MatchSpace;
struct MatchResult;

// The dense map of a finished match (Matcher::run on shapes, not landmarks): the rows of its
// matches (leaving out those marked outliers when `drop_outliers`) from the match's space and
// the final target rows run() returned, then dense_map. Source vertex v -> target vertex, -1 when
// unreached. kInvalidArgument for a sample-set match, landmarks or coarse copies, rows that do
// not belong to the result; the failures of dense_map.
Result<std::vector<std::int64_t>> dense_map_of_match(const MatchSpace& space, const MatchResult& result,
                                                     const GeodesicRows& final_target_rows, bool drop_outliers,
                                                     const DenseMapOptions& options = {},
                                                     const CancelToken* cancel = nullptr);

}  // namespace isocorr
