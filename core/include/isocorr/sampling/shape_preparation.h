// Per-mesh work that does not depend on the other shape: edge graph, mesh report, farthest
// point samples with their geodesic rows, the normaliser and the sample distance matrix.
// This is what the service caches per mesh hash and sampling options.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "isocorr/geodesics/distance_solver.h"
#include "isocorr/mesh/edge_graph.h"
#include "isocorr/geodesics/geodesics.h"
#include "isocorr/mesh/mesh.h"
#include "isocorr/descriptors/orientation.h"
#include "isocorr/util/progress.h"
#include "isocorr/sampling/sample_set.h"
#include "isocorr/util/status.h"

namespace isocorr {

// Distances the GA and adaptive sampling use instead of the shape's own (GeodesicMethod::
// kHybrid): heat-method rows at the same samples, their matrix, normaliser and solver.
struct RefinementDistances {
  GeodesicRows rows;     // one row per sample, sample order (raw)
  SampleSet samples;     // normalised by `diameter`
  double diameter = 0;   // the largest finite entry of the rows
  DistanceSolver solver;
};

struct PreparedShape {
  TriangleMesh mesh;
  EdgeGraph graph;
  MeshReport report;
  VertexNormals normals;  // consistently oriented, outward (see orientation.h)
  GeodesicRows rows;   // one full row per sample (raw, mesh units), sample order
  SampleSet samples;   // N x N normalised distances among the samples
  double diameter = 0; // reference maximum geodesic distance (mesh units)
  DistanceSolver solver;  // where every distance row of this shape comes from
  std::vector<double> vertex_areas;    // barycentric, mesh units squared
  std::vector<float> sample_profiles;  // disk_area_profiles of the samples (disk_area_profile.h)
  double seconds = 0;  // wall time of the preparation
  // Empty: vertex ids are the mesh's own. Else `mesh` is a coarse copy (landmarks only) and
  // its vertex v stands for vertex original_vertex[v] of the mesh that was given.
  std::vector<std::uint32_t> original_vertex;
  // With original_vertex: the mesh that was given, kept so that a match that needs it at full
  // resolution (a part's landmarks come from a full match, matcher.h) can prepare it again.
  std::shared_ptr<const TriangleMesh> given_mesh;
  // Set by GeodesicMethod::kHybrid on a mesh without obtuse slivers; null otherwise.
  std::shared_ptr<const RefinementDistances> refinement;

  // The mesh as it was given: given_mesh when `mesh` is a coarse copy, else `mesh`. O(1).
  const TriangleMesh& full_mesh() const { return given_mesh ? *given_mesh : mesh; }

  // Approximate memory held, for cache accounting.
  std::size_t bytes() const;
};

// Builds the edge graph, samples `n_samples` vertices (farthest point sampling, started from
// an extreme point) and computes the reference diameter (kReferenceSamples FPS rows, so at
// least that many Dijkstra runs whatever n_samples is). Fails with kInvalidArgument when the
// largest component has fewer than max(n_samples, 3) vertices, or kCancelled/kDeadlineExceeded.
// O(max(N, 100) (V + E) log V) time, 4 max(N, 100) V bytes transiently, 4 N V kept.
// `method` chooses the distances (distance_solver.h); with kHeat the diameter is the heat
// method's too; kHybrid prepares as kDijkstra and adds `refinement` (N heat rows) when at most
// 0.5% of the faces have an angle above 150 degrees, else says in the report that it fell back.
// Uses an idle core of the process's pool when there is one (util/parallel.h); the result does
// not depend on it.
Result<PreparedShape> prepare_shape(TriangleMesh mesh, std::size_t n_samples,
                                    const CancelToken* cancel = nullptr,
                                    GeodesicMethod method = GeodesicMethod::kDijkstra);

// Landmarks of meshes above kLandmarkCoarseAbove vertices are computed on a coarse copy of
// about kLandmarkMeshVertices (vertex_clustering.h): extremities and their orientation survive
// the coarsening, and the landmarks of a 50K-vertex pair take half the time. Smaller meshes
// are used as they are (their landmarks take well under half a second anyway; a copy of a
// mesh only somewhat larger than the target changes choices more than it saves).
inline constexpr std::size_t kLandmarkCoarseAbove = 30000;
inline constexpr std::size_t kLandmarkMeshVertices = 16000;

// prepare_shape for the landmarks mode: on a coarse copy (original_vertex and given_mesh set)
// when the mesh has more than kLandmarkCoarseAbove vertices, else on the mesh itself. The
// report is the original mesh's. Same errors as prepare_shape. O(V + F) plus prepare_shape on the copy.
Result<PreparedShape> prepare_landmark_shape(TriangleMesh mesh, std::size_t n_samples,
                                             const CancelToken* cancel = nullptr,
                                             GeodesicMethod method = GeodesicMethod::kDijkstra);

}  // namespace isocorr
