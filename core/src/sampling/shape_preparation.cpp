#include "isocorr/sampling/shape_preparation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <string>

#include "isocorr/descriptors/disk_area_profile.h"
#include "isocorr/sampling/farthest_point_sampling.h"
#include "isocorr/util/parallel.h"
#include "isocorr/util/vec3.h"
#include "isocorr/mesh/mesh_report.h"
#include "isocorr/mesh/vertex_clustering.h"

namespace isocorr {
namespace {

// Above this share of obtuse slivers the heat method is not trusted.
constexpr double kSliverShareLimit = 0.005;
// Nor when its distance from sample i to sample j and from j to i differ by more than this
// share of the diameter on some pair: a true distance is symmetric, a failed solve is not (what
// the meshes measured: docs/algorithm.md).
constexpr double kHeatAsymmetryLimit = 0.2;

// Share of faces with an angle above 150 degrees. O(F).
double sliver_share(const TriangleMesh& mesh) {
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
  return mesh.triangles.empty() ? 0.0 : static_cast<double>(slivers) / static_cast<double>(mesh.triangles.size());
}

// Heat-method rows at `samples`, normalised by their largest finite entry.
Result<std::shared_ptr<const RefinementDistances>> heat_refinement(DistanceSolver solver, const EdgeGraph& graph,
                                                                   const std::vector<std::uint32_t>& samples,
                                                                   const CancelToken* cancel) {
  auto out = std::make_shared<RefinementDistances>();
  out->solver = std::move(solver);
  out->rows = GeodesicRows(graph.n_vertices());
  out->rows.reserve(samples.size());
  // Two blocks of sources per call (heat_geodesics.h: a block shares each pass over the
  // factors), one per thread as the preparation's halves are: the second runs on an idle core
  // when there is one (the other shape of a pair may be done first), else after the first.
  const std::span<const std::uint32_t> all(samples);
  constexpr std::size_t kCall = 2 * HeatGeodesics::kBlock;
  for (std::size_t b = 0; b < all.size(); b += kCall) {
    if (cancel && cancel->stop_requested()) {
      return Error{cancel->cancelled() ? ErrorCode::kCancelled : ErrorCode::kDeadlineExceeded, "preparation stopped"};
    }
    out->rows.compute(graph, out->solver, all.subspan(b, std::min(kCall, all.size() - b)), 2);
  }
  double largest = 0;
  for (std::size_t r = 0; r < out->rows.n_rows(); ++r) {
    for (float d : out->rows.row(r)) {
      if (std::isfinite(d) && d != kUnreachable) largest = std::max(largest, static_cast<double>(d));
    }
  }
  if (!(largest > 0)) return invalid_argument("heat-method distances are all zero");
  out->diameter = largest;
  out->samples = SampleSet::from_rows(out->rows, samples.size(), largest);
  return std::shared_ptr<const RefinementDistances>(std::move(out));
}

}  // namespace

// The heat method's two sparse Cholesky factors, per vertex: measured from peak RSS (TOSCA
// david, 52K vertices: ~1000 bytes a vertex with the solves' work vectors).
constexpr std::size_t kHeatFactorBytesPerVertex = 1000;

std::size_t PreparedShape::bytes() const {
  return rows.bytes() + mesh.positions.size() * sizeof(Vec3) +
         mesh.triangles.size() * sizeof(Triangle) + graph.n_edges() * 2 * sizeof(EdgeGraph::Neighbor) +
         samples.size() * samples.size() * sizeof(float) + vertex_areas.size() * sizeof(double) +
         sample_profiles.size() * sizeof(float) +
         (given_mesh ? given_mesh->positions.size() * sizeof(Vec3) + given_mesh->triangles.size() * sizeof(Triangle) : 0) +
         (refinement ? refinement->rows.bytes() + refinement->samples.size() * refinement->samples.size() * sizeof(float) +
                           kHeatFactorBytesPerVertex * mesh.n_vertices()
                     : 0);
}

Result<PreparedShape> prepare_shape(TriangleMesh mesh, std::size_t n_samples,
                                    const CancelToken* cancel, GeodesicMethod method) {
  const auto t0 = std::chrono::steady_clock::now();
  if (n_samples < 3) {
    return invalid_argument("need at least 3 samples, got " + std::to_string(n_samples));
  }
  PreparedShape out;
  // The cotangent Laplacian misbehaves around obtuse slivers (negative weights).
  const double slivers = method == GeodesicMethod::kDijkstra ? 0.0 : sliver_share(mesh);
  const bool heat_unreliable = slivers > kSliverShareLimit;
  const bool refine = method == GeodesicMethod::kHybrid && !heat_unreliable;
  // Two independent halves, the second on an idle core if there is one (else after the first,
  // on this thread; the results are the same either way): the edge graph and farthest point
  // sampling; the normals, vertex areas and the hybrid's heat factorisation.
  std::optional<Result<DistanceSolver>> solver, heat_solver;
  std::optional<Result<FarthestPointSamples>> fps;
  std::size_t count = 0;
  parallel_for(2, 2, [&](std::size_t b, std::size_t e) {
    for (std::size_t half = b; half < e; ++half) {
      if (half == 0) {
        out.graph = EdgeGraph::build(mesh);
        count = std::max(n_samples, std::min(kReferenceSamples, out.graph.component_size(0)));
        solver.emplace(DistanceSolver::create(mesh, method));
        if (*solver) fps.emplace(farthest_point_sampling(out.graph, count, cancel, mesh.positions, &**solver));
      } else {
        out.normals = compute_vertex_normals(mesh);
        out.vertex_areas = barycentric_vertex_areas(mesh);
        if (refine) heat_solver.emplace(DistanceSolver::create(mesh, GeodesicMethod::kHeat));
      }
    }
  });
  out.report = analyze_mesh(mesh, out.graph);
  if (!out.normals.note.empty()) out.report.warnings.push_back(out.normals.note);
  const std::string sliver_note = std::to_string(static_cast<int>(slivers * 1000 + 0.5) / 10.0).substr(0, 4) +
                                  "% of faces have an angle above 150 degrees: heat-method distances are unreliable";
  if (method == GeodesicMethod::kHeat && heat_unreliable) {
    out.report.warnings.push_back(sliver_note + " on such meshes (--geodesics dijkstra)");
  }
  if (method == GeodesicMethod::kHybrid && heat_unreliable) {
    out.report.warnings.push_back(sliver_note + ", so this mesh uses edge paths throughout");
  }
  if (!*solver) return solver->error();
  out.solver = std::move(**solver);
  if (!*fps) return fps->error();
  FarthestPointSamples& sampled = **fps;
  DijkstraWorkspace work;
  out.diameter = reference_diameter(out.graph, sampled.start_row, sampled.rows, work, &out.solver);
  if (!(out.diameter > 0)) return invalid_argument("mesh has zero extent (all sampled vertices coincide)");
  out.rows = std::move(sampled.rows);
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
  out.sample_profiles = disk_area_profiles(out.vertex_areas, out.rows, out.diameter);
  if (refine) {
    if (!*heat_solver) return heat_solver->error();
    auto refinement = heat_refinement(std::move(**heat_solver), out.graph, out.rows.sources(), cancel);
    if (!refinement) return refinement.error();
    const RefinementDistances& heat = **refinement;
    double asymmetry = 0;
    for (std::size_t i = 0; i < n_samples; ++i) {
      for (std::size_t j = 0; j < i; ++j) {
        asymmetry = std::max(asymmetry, std::abs(static_cast<double>(heat.rows.row(i)[heat.rows.source(j)]) -
                                                 heat.rows.row(j)[heat.rows.source(i)]) / heat.diameter);
      }
    }
    if (asymmetry > kHeatAsymmetryLimit) {
      out.report.warnings.push_back("heat-method distances are not symmetric (up to " +
                                    std::to_string(static_cast<int>(asymmetry * 100 + 0.5)) +
                                    "% of the diameter apart), so this mesh uses edge paths throughout");
    } else {
      out.refinement = std::move(*refinement);
    }
  }
  out.mesh = std::move(mesh);
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

Result<PreparedShape> prepare_landmark_shape(TriangleMesh mesh, std::size_t n_samples,
                                             const CancelToken* cancel, GeodesicMethod method) {
  if (mesh.n_vertices() <= kLandmarkCoarseAbove) return prepare_shape(std::move(mesh), n_samples, cancel, method);
  const auto t0 = std::chrono::steady_clock::now();
  // The report only: its counts from the faces, without the graph's adjacency and search order
  // (most of this mesh's own cost here; the copy is what is searched).
  MeshReport report = analyze_mesh(mesh, mesh_topology(mesh));
  auto given = std::make_shared<const TriangleMesh>(std::move(mesh));
  auto coarse = cluster_vertices(*given, kLandmarkMeshVertices);
  if (!coarse) return coarse.error();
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
  prepared->given_mesh = std::move(given);
  prepared->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return prepared;
}

}  // namespace isocorr
