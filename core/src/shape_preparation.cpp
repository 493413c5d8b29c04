#include "isocorr/shape_preparation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "isocorr/disk_area_profile.h"
#include "isocorr/farthest_point_sampling.h"
#include "isocorr/vec3.h"
#include "isocorr/vertex_clustering.h"

namespace isocorr {

std::size_t PreparedShape::bytes() const {
  return rows.bytes() + mesh.positions.size() * sizeof(Vec3) +
         mesh.triangles.size() * sizeof(Triangle) + graph.n_edges() * 2 * sizeof(EdgeGraph::Neighbor) +
         samples.size() * samples.size() * sizeof(float) + vertex_areas.size() * sizeof(double) +
         sample_profiles.size() * sizeof(float);
}

Result<PreparedShape> prepare_shape(TriangleMesh mesh, std::size_t n_samples,
                                    const CancelToken* cancel, GeodesicMethod method) {
  const auto t0 = std::chrono::steady_clock::now();
  if (n_samples < 3) {
    return invalid_argument("need at least 3 samples, got " + std::to_string(n_samples));
  }
  PreparedShape out;
  out.graph = EdgeGraph::build(mesh);
  out.report = analyze_mesh(mesh, out.graph);
  out.normals = compute_vertex_normals(mesh);
  if (!out.normals.note.empty()) out.report.warnings.push_back(out.normals.note);
  const std::size_t count = std::max(n_samples, std::min(kReferenceSamples, out.graph.component_size(0)));
  if (method == GeodesicMethod::kHeat) {
    // The cotangent Laplacian misbehaves around obtuse slivers (negative weights); say so.
    std::size_t slivers = 0;
    for (const Triangle& t : mesh.triangles) {
      for (int c = 0; c < 3; ++c) {
        const Vec3& p = mesh.positions[t[static_cast<std::size_t>(c)]];
        const Vec3 u = sub(mesh.positions[t[static_cast<std::size_t>((c + 1) % 3)]], p);
        const Vec3 v = sub(mesh.positions[t[static_cast<std::size_t>((c + 2) % 3)]], p);
        const double nu = norm(u), nv = norm(v);
        if (nu > 0 && nv > 0 && dot(u, v) / (nu * nv) < -0.8660254) {  // angle above 150 degrees
          ++slivers;
          break;
        }
      }
    }
    const double share = mesh.triangles.empty() ? 0.0 : static_cast<double>(slivers) / static_cast<double>(mesh.triangles.size());
    if (share > 0.005) {
      out.report.warnings.push_back(std::to_string(static_cast<int>(share * 1000 + 0.5) / 10.0).substr(0, 4) +
                                    "% of faces have an angle above 150 degrees: heat-method distances are unreliable "
                                    "on such meshes (--geodesics dijkstra)");
    }
  }
  auto solver = DistanceSolver::create(mesh, method);
  if (!solver) return solver.error();
  out.solver = std::move(*solver);
  auto fps = farthest_point_sampling(out.graph, count, cancel, mesh.positions, &out.solver);
  if (!fps) return fps.error();
  DijkstraWorkspace work;
  out.diameter = reference_diameter(out.graph, fps->start_row, fps->rows, work, &out.solver);
  if (!(out.diameter > 0)) return invalid_argument("mesh has zero extent (all sampled vertices coincide)");
  out.rows = std::move(fps->rows);
  out.rows.truncate(n_samples);
  out.samples = SampleSet::from_rows(out.rows, n_samples, out.diameter);
  // Farthest point sampling only returns two samples at distance zero once every vertex is
  // already covered: the component has fewer distinct positions than samples asked for.
  for (std::size_t i = 0; i < n_samples; ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (out.samples.distance(i, j) == 0) {
        return invalid_argument("the largest component has fewer than " + std::to_string(n_samples) +
                                " vertices at distinct positions");
      }
    }
  }
  out.vertex_areas = barycentric_vertex_areas(mesh);
  out.sample_profiles = disk_area_profiles(out.vertex_areas, out.rows, out.diameter);
  out.mesh = std::move(mesh);
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

Result<PreparedShape> prepare_landmark_shape(TriangleMesh mesh, std::size_t n_samples,
                                             const CancelToken* cancel, GeodesicMethod method) {
  if (mesh.n_vertices() <= kLandmarkCoarseAbove) return prepare_shape(std::move(mesh), n_samples, cancel, method);
  const auto t0 = std::chrono::steady_clock::now();
  MeshReport report = analyze_mesh(mesh, EdgeGraph::build(mesh));
  auto coarse = cluster_vertices(mesh, kLandmarkMeshVertices);
  if (!coarse) return coarse.error();
  mesh = TriangleMesh{};  // the original is not needed any more
  auto prepared = prepare_shape(std::move(coarse->mesh), n_samples, cancel, method);
  if (!prepared) return prepared;
  // The coarse copy's own notes (its orientation) matter too; its counts do not.
  for (const std::string& w : prepared->report.warnings) {
    if (std::find(report.warnings.begin(), report.warnings.end(), w) == report.warnings.end() &&
        w == prepared->normals.note) {
      report.warnings.push_back("coarse copy: " + w);
    }
  }
  prepared->report = std::move(report);
  prepared->original_vertex = std::move(coarse->original_vertex);
  prepared->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return prepared;
}

}  // namespace isocorr
