#include "isocorr/geodesics/distance_solver.h"

#include <string>

#include "isocorr/geodesics/geodesics.h"

namespace isocorr {

const char* geodesic_method_name(GeodesicMethod method) {
  switch (method) {
    case GeodesicMethod::kHeat: return "heat";
    case GeodesicMethod::kHybrid: return "hybrid";
    case GeodesicMethod::kDijkstra: break;
  }
  return "dijkstra";
}

Result<GeodesicMethod> geodesic_method_from_name(std::string_view name) {
  if (name == "dijkstra") return GeodesicMethod::kDijkstra;
  if (name == "heat") return GeodesicMethod::kHeat;
  if (name == "hybrid") return GeodesicMethod::kHybrid;
  return invalid_argument("unknown geodesic method '" + std::string(name) + "' (expected dijkstra, heat or hybrid)");
}

Result<DistanceSolver> DistanceSolver::create(const TriangleMesh& mesh, GeodesicMethod method) {
  DistanceSolver solver;
  if (method == GeodesicMethod::kHeat) {
    auto heat = HeatGeodesics::build(mesh);
    if (!heat) return heat.error();
    solver.heat_ = std::move(*heat);
  }
  return solver;
}

void DistanceSolver::distances(const EdgeGraph& graph, std::uint32_t source, std::span<float> out) const {
  if (heat_) {
    heat_->distances(graph, source, out);
    return;
  }
  thread_local DijkstraWorkspace work;
  dijkstra(graph, source, out, work);
}

void DistanceSolver::distances(const EdgeGraph& graph, std::span<const std::uint32_t> sources,
                               std::span<const std::span<float>> out) const {
  if (heat_) {
    heat_->distances(graph, sources, out);
    return;
  }
  for (std::size_t r = 0; r < sources.size(); ++r) distances(graph, sources[r], out[r]);
}

}  // namespace isocorr
