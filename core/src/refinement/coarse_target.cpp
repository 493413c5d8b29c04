#include "isocorr/refinement/coarse_target.h"

#include <cmath>
#include <limits>

#include "isocorr/geodesics/distance_solver.h"
#include "isocorr/mesh/vertex_clustering.h"
#include "isocorr/util/vec3.h"

namespace isocorr {

std::size_t coarse_target_vertices(std::size_t source_vertices, double source_area, std::size_t target_vertices,
                                   double target_area, std::size_t samples) {
  if (!(source_area > 0) || !(target_area > 0) || source_vertices == 0 || target_vertices <= kCoarseTargetAbove) return 0;
  const double source_density = static_cast<double>(source_vertices) / source_area;
  const double target_density = static_cast<double>(target_vertices) / target_area;
  if (target_density < kCoarseTargetDensityRatio * source_density) return 0;
  const double copy = std::round(target_area * source_density);
  if (!(copy >= static_cast<double>(kCoarseTargetVerticesPerSample * samples))) return 0;
  return static_cast<std::size_t>(copy);
}

Result<CoarseTarget> make_coarse_target(const TriangleMesh& target, std::size_t vertices) {
  auto clustered = cluster_vertices(target, vertices);
  if (!clustered) return clustered.error();
  CoarseTarget out;
  out.mesh = std::move(clustered->mesh);
  out.original_vertex = std::move(clustered->original_vertex);
  out.graph = EdgeGraph::build(out.mesh);
  out.copy_vertex = std::move(clustered->group);
  const std::size_t nc = out.mesh.n_vertices();
  for (std::uint32_t v = 0; v < out.copy_vertex.size(); ++v) {
    std::uint32_t& c = out.copy_vertex[v];
    if (c != ~0u && out.graph.in_largest_component(c)) continue;
    // Rare (a group the clustering cut off, a vertex in no triangle): the nearest copy vertex of
    // the largest component in space, the first on ties.
    double best = std::numeric_limits<double>::infinity();
    for (std::uint32_t k = 0; k < nc; ++k) {
      if (!out.graph.in_largest_component(k)) continue;
      const Vec3 d = sub(out.mesh.positions[k], target.positions[v]);
      if (dot(d, d) < best) {
        best = dot(d, d);
        c = k;
      }
    }
  }
  return out;
}

void calibrate_coarse_target(CoarseTarget& copy, const GeodesicRows& target_rows, unsigned threads) {
  const std::size_t n = target_rows.n_rows();
  std::vector<std::uint32_t> at(n);
  for (std::size_t i = 0; i < n; ++i) at[i] = copy.copy_vertex[target_rows.source(i)];
  GeodesicRows rows(copy.mesh.n_vertices());
  rows.compute(copy.graph, DistanceSolver{}, at, threads);
  double on_copy = 0, on_target = 0;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t l = 0; l < n; ++l) {
      if (l == i) continue;
      const float c = rows.row(i)[at[l]], t = target_rows.row(i)[copy.original_vertex[at[l]]];
      if (c == kUnreachable || t == kUnreachable || !std::isfinite(c) || !std::isfinite(t)) continue;
      on_copy += c;
      on_target += t;
    }
  }
  copy.scale = on_copy > 0 && on_target > 0 ? on_copy / on_target : 1.0;
  copy.sample_rows = std::move(rows);
}

}  // namespace isocorr
