// Which geodesic distances a job uses, behind one call: Dijkstra along mesh edges (the paper)
// or the heat method (heat_geodesics.h). Sampling, descriptors, fitness and adaptive sampling
// all take their distance rows from the shape's solver; evaluation always uses Dijkstra, as
// the independent evaluator does.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string_view>

#include "isocorr/edge_graph.h"
#include "isocorr/heat_geodesics.h"
#include "isocorr/mesh.h"
#include "isocorr/status.h"

namespace isocorr {

enum class GeodesicMethod { kDijkstra, kHeat };

// "dijkstra" or "heat".
const char* geodesic_method_name(GeodesicMethod method);
// Parses a name; kInvalidArgument for anything else.
Result<GeodesicMethod> geodesic_method_from_name(std::string_view name);

class DistanceSolver {
 public:
  DistanceSolver() = default;  // Dijkstra

  // Dijkstra needs nothing; the heat method factors its two systems here (heat_geodesics.h).
  static Result<DistanceSolver> create(const TriangleMesh& mesh, GeodesicMethod method);

  GeodesicMethod method() const { return heat_ ? GeodesicMethod::kHeat : GeodesicMethod::kDijkstra; }

  // Distances from `source` to every vertex of `graph`'s mesh (mesh units, kUnreachable
  // outside its component), written to `out`. Thread-safe.
  void distances(const EdgeGraph& graph, std::uint32_t source, std::span<float> out) const;

 private:
  std::shared_ptr<const HeatGeodesics> heat_;
};

}  // namespace isocorr
