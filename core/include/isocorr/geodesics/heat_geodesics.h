// Geodesic distances by the heat method (Crane, Weischedel, Wardetzky 2013): diffuse heat
// from the source for a short time t, normalise the negated gradient of the heat to a unit
// field, and recover the distance whose gradient best fits it (a Poisson equation). Both
// linear systems use the cotangent Laplacian and the lumped mass matrix and are factored once
// per mesh (Eigen's sparse LDL^T, one ordering for both); each source then costs two
// back-substitutions, and a block of up to kBlock sources shares each pass over the factors.
// Unlike edge paths (Dijkstra), the result does not depend much on the triangulation.
#pragma once

#include <cstdint>
#include <memory>
#include <span>

#include "isocorr/mesh/edge_graph.h"
#include "isocorr/mesh/mesh.h"
#include "isocorr/util/status.h"

namespace isocorr {

class HeatGeodesics {
 public:
  // Factors (M + t K+) and (K + eps M) for the mesh, K the cotangent stiffness matrix, K+ the
  // same with its negative edge weights set to zero, M the barycentric mass matrix, t =
  // time_factor x (mean edge length)^2 (the paper's 1). With K+ the heat system is an M-matrix,
  // so the heat far from the source (1e-30 of the peak and less) keeps its relative precision;
  // with K's negative weights (obtuse triangles) rounding swamps it, and distances beyond a few
  // dozen edges come out wrong and asymmetric (docs/algorithm.md).
  // Fails with kInvalidArgument when a factorisation fails (degenerate mesh). O(V^1.5) time
  // and memory typical for surface meshes.
  static constexpr double kDefaultTimeFactor = 1.0;
  static Result<std::shared_ptr<const HeatGeodesics>> build(const TriangleMesh& mesh,
                                                            double time_factor = kDefaultTimeFactor);

  // Distances (mesh units) from `source` to every vertex, written to `out` (size #V); the
  // source is 0, vertices outside its connected component (per `graph`) are kUnreachable.
  // Thread-safe. O(fill-in of the factors + F). Each solve's passes over the factors run on
  // up to `threads` threads (0: one per core), with the same result on any number.
  void distances(const EdgeGraph& graph, std::uint32_t source, std::span<float> out, unsigned threads = 1) const;

  // The same for several sources at once: row r of `out` (size #V each) gets the distances from
  // sources[r]. Sources are solved in blocks of kBlock, each block one pass over the factors, so
  // a block costs far less than kBlock single runs (the passes are memory-bound). Thread-safe.
  static constexpr std::size_t kBlock = 8;
  void distances(const EdgeGraph& graph, std::span<const std::uint32_t> sources,
                 std::span<const std::span<float>> out, unsigned threads = 1) const;

  // Memory held: the two factors, the per-face operators and the faces by side of the split.
  std::size_t bytes() const;

  ~HeatGeodesics();
  HeatGeodesics(const HeatGeodesics&) = delete;
  HeatGeodesics& operator=(const HeatGeodesics&) = delete;

 private:
  HeatGeodesics();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace isocorr
