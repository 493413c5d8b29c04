// Which geodesic distances a job uses, behind one call: Dijkstra along mesh edges (the paper)
// or the heat method (heat_geodesics.h). Sampling, descriptors, fitness and adaptive sampling
// all take their distance rows from the shape's solver; evaluation always uses Dijkstra, as
// the independent evaluator does.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string_view>

#include "isocorr/mesh/edge_graph.h"
#include "isocorr/geodesics/heat_geodesics.h"
#include "isocorr/mesh/mesh.h"
#include "isocorr/util/status.h"

namespace isocorr {

// kHybrid: edge paths (Dijkstra) choose the samples and the initial bijection; the heat
// method's distances at the same samples drive the GA and adaptive sampling, on meshes
// without obtuse slivers (shape_preparation.h).
enum class GeodesicMethod { kDijkstra, kHeat, kHybrid };

// "dijkstra", "heat" or "hybrid".
const char* geodesic_method_name(GeodesicMethod method);
// Parses a name; kInvalidArgument for anything else.
Result<GeodesicMethod> geodesic_method_from_name(std::string_view name);

class DistanceSolver {
 public:
  DistanceSolver() = default;  // Dijkstra

  // Dijkstra needs nothing; the heat method factors its two systems here (heat_geodesics.h).
  // kHybrid gives Dijkstra (the heat part is the shape's refinement distances).
  static Result<DistanceSolver> create(const TriangleMesh& mesh, GeodesicMethod method);

  // The same solver with a cache of up to `rows` rows, kept by source vertex (least recently
  // used dropped first) and shared by the copies of the result: a search that comes back to a
  // vertex (adaptive sampling, re-assignment) computes its row once. The rows are the solver's
  // own, so results do not change. Memory: up to 4 rows #V bytes, taken in huge-page chunks as
  // rows are kept. One cache serves one graph (its rows are #V long). Thread-safe.
  DistanceSolver cached(std::size_t rows) const;
  // Rows the cache served and rows it had to compute (0 without a cache).
  std::size_t cache_hits() const;
  std::size_t cache_misses() const;

  GeodesicMethod method() const { return heat_ ? GeodesicMethod::kHeat : GeodesicMethod::kDijkstra; }

  // Distances from `source` to every vertex of `graph`'s mesh (mesh units, kUnreachable
  // outside its component), written to `out`. Thread-safe.
  void distances(const EdgeGraph& graph, std::uint32_t source, std::span<float> out) const;

  // The distances from each of `sources` into the matching row of `out` (each #V long): the
  // heat method solves them in blocks (heat_geodesics.h, several times cheaper per source than
  // one at a time), Dijkstra one after the other. Results equal the single-source call's.
  // Thread-safe. `threads` (0: one per core): the sources are spread over that many; fewer heat
  // sources than threads share them inside each solve (heat_geodesics.h). The rows do not
  // depend on it.
  void distances(const EdgeGraph& graph, std::span<const std::uint32_t> sources,
                 std::span<const std::span<float>> out, unsigned threads = 1) const;

 private:
  // The distances themselves, uncached.
  void compute(const EdgeGraph& graph, std::span<const std::uint32_t> sources, std::span<const std::span<float>> out,
               unsigned threads) const;

  struct RowCache;
  std::shared_ptr<const HeatGeodesics> heat_;
  std::shared_ptr<RowCache> cache_;
};

}  // namespace isocorr
