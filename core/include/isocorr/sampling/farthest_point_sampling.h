// Evenly spaced samples by geodesic farthest point sampling (Eldar et al. 1997).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "isocorr/geodesics/distance_solver.h"
#include "isocorr/mesh/mesh.h"

#include "isocorr/geodesics/geodesics.h"
#include "isocorr/util/progress.h"
#include "isocorr/util/status.h"

namespace isocorr {

struct FarthestPointSamples {
  std::vector<float> start_row;  // row of the start probe (see farthest_point_sampling)
  GeodesicRows rows;             // one row per sample, in sampling order (raw, mesh units)
  std::vector<std::uint32_t> samples() const { return rows.sources(); }
};

// The probe farthest point sampling starts from: with positions, the vertex of the largest
// component farthest (Euclidean) from that component's centroid, which does not depend on how
// the vertices are numbered; without, the lowest vertex id of the largest component (vertex 0
// when it lies there, as ../shared/evaluator does). O(V).
std::uint32_t extreme_probe(const EdgeGraph& graph, std::span<const Vec3> positions = {});

// Samples `count` vertices of the largest connected component. The first sample is an extreme
// point: the vertex geodesically farthest from extreme_probe(graph, positions); each next one
// is the vertex farthest from all chosen so far (ties: lowest id). Deterministic, and a shorter
// run is a prefix of a longer one.
// Fails with kInvalidArgument when the largest component has fewer than `count` vertices, and
// kCancelled when `cancel` fires. O(count (V + E) log V) time; rows use 4 count V bytes.
// `solver` (optional) gives the distances; Dijkstra without it.
Result<FarthestPointSamples> farthest_point_sampling(const EdgeGraph& graph, std::size_t count,
                                                     const CancelToken* cancel = nullptr,
                                                     std::span<const Vec3> positions = {},
                                                     const DistanceSolver* solver = nullptr);

}  // namespace isocorr
