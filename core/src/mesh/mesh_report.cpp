#include "isocorr/mesh/mesh_report.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <string>
#include <vector>

#include "isocorr/util/disjoint_sets.h"

namespace isocorr {

MeshTopology mesh_topology(const TriangleMesh& mesh) {
  const std::size_t n = mesh.n_vertices();
  MeshTopology out;
  // Face sides grouped by their lower vertex (a counting sort: two passes over the faces), each
  // holding its higher vertex; within a group, equal entries are the sides of one edge.
  std::vector<std::uint32_t> start(n + 1, 0);
  for (const Triangle& t : mesh.triangles) {
    for (std::size_t c = 0; c < 3; ++c) ++start[std::min(t[c], t[(c + 1) % 3]) + 1];
  }
  std::partial_sum(start.begin(), start.end(), start.begin());
  std::vector<std::uint32_t> higher(start[n]);
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (const Triangle& t : mesh.triangles) {
      for (std::size_t c = 0; c < 3; ++c) {
        const std::uint32_t a = t[c], b = t[(c + 1) % 3];
        higher[fill[std::min(a, b)]++] = std::max(a, b);
      }
    }
  }
  std::vector<std::uint8_t> referenced(n, 0);
  DisjointSets groups(n);
  for (std::uint32_t a = 0; a < n; ++a) {
    const auto first = higher.begin() + start[a], last = higher.begin() + start[a + 1];
    if (first == last) continue;
    referenced[a] = 1;
    std::sort(first, last);
    for (auto i = first; i != last;) {
      auto j = i;
      while (j != last && *j == *i) ++j;
      const auto faces = j - i;
      if (faces == 1) ++out.boundary_edges;
      if (faces >= 3) ++out.nonmanifold_edges;
      referenced[*i] = 1;
      groups.join(a, *i);
      i = j;
    }
  }
  std::vector<std::uint32_t> size(n, 0);
  for (std::uint32_t v = 0; v < n; ++v) {
    ++size[groups.root(v)];
    out.unreferenced_vertices += referenced[v] ? 0 : 1;
  }
  for (std::uint32_t v = 0; v < n; ++v) {
    if (size[v] == 0) continue;
    ++out.n_components;
    out.largest_component_size = std::max<std::size_t>(out.largest_component_size, size[v]);
  }
  return out;
}

MeshReport analyze_mesh(const TriangleMesh& mesh, const MeshTopology& topology) {
  MeshReport r;
  r.n_vertices = mesh.n_vertices();
  r.n_faces = mesh.n_faces();
  r.n_components = topology.n_components;
  r.largest_component_size = topology.largest_component_size;
  r.boundary_edges = topology.boundary_edges;
  r.nonmanifold_edges = topology.nonmanifold_edges;
  r.unreferenced_vertices = topology.unreferenced_vertices;
  for (const Triangle& t : mesh.triangles) {
    const Vec3 &a = mesh.positions[t[0]], &b = mesh.positions[t[1]], &c = mesh.positions[t[2]];
    const double ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
    const double vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
    const double cx = uy * vz - uz * vy, cy = uz * vx - ux * vz, cz = ux * vy - uy * vx;
    const double area2 = std::sqrt(cx * cx + cy * cy + cz * cz);
    const double scale = ux * ux + uy * uy + uz * uz + vx * vx + vy * vy + vz * vz;
    if (area2 <= 1e-12 * scale) ++r.zero_area_faces;
  }
  const std::size_t isolated_components = r.unreferenced_vertices;
  if (r.n_components > 1 + isolated_components || r.unreferenced_vertices > 0) {
    r.warnings.push_back("matching uses the largest connected component (" +
                         std::to_string(r.largest_component_size) + " of " +
                         std::to_string(r.n_vertices) + " vertices, " +
                         std::to_string(r.n_components) + " components); other vertices are "
                         "never matched");
  }
  if (r.boundary_edges > 0) {
    r.warnings.push_back("mesh has holes (" + std::to_string(r.boundary_edges) +
                         " boundary edges); geodesics go around them");
  }
  if (r.nonmanifold_edges > 0) {
    r.warnings.push_back(std::to_string(r.nonmanifold_edges) +
                         " non-manifold edges (three or more faces); kept in the edge graph");
  }
  if (r.zero_area_faces > 0) {
    r.warnings.push_back(std::to_string(r.zero_area_faces) +
                         " zero-area faces; their edges are kept in the edge graph");
  }
  return r;
}

}  // namespace isocorr
