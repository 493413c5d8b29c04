#include "isocorr/mesh/vertex_clustering.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <unordered_map>
#include <unordered_set>

#include "isocorr/util/disjoint_sets.h"

namespace isocorr {
namespace {

double triangle_area(const TriangleMesh& m, const Triangle& t) {
  const Vec3 &a = m.positions[t[0]], &b = m.positions[t[1]], &c = m.positions[t[2]];
  const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  const double x = u[1] * v[2] - u[2] * v[1], y = u[2] * v[0] - u[0] * v[2], z = u[0] * v[1] - u[1] * v[0];
  return 0.5 * std::sqrt(x * x + y * y + z * z);
}

}  // namespace

Result<ClusteredMesh> cluster_vertices(const TriangleMesh& mesh, std::size_t target_vertices) {
  if (target_vertices == 0) return invalid_argument("vertex clustering needs a positive target count");
  const std::size_t nv = mesh.n_vertices();
  ClusteredMesh out;
  if (nv <= target_vertices) {
    out.mesh = mesh;
    out.original_vertex.resize(nv);
    std::iota(out.original_vertex.begin(), out.original_vertex.end(), 0u);
    out.group = out.original_vertex;
    return out;
  }
  double area = 0;
  for (const Triangle& t : mesh.triangles) area += triangle_area(mesh, t);
  if (!(area > 0) || !std::isfinite(area)) return invalid_argument("vertex clustering needs a mesh with area");
  const double h = std::sqrt(area / static_cast<double>(target_vertices));

  Vec3 lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
          std::numeric_limits<double>::infinity()};
  for (const Vec3& p : mesh.positions) {
    for (int d = 0; d < 3; ++d) lo[d] = std::min(lo[d], p[d]);
  }
  // Cube of each vertex, packed into 64 bits (21 bits an axis: ample for any sensible target).
  std::vector<std::uint64_t> cube(nv);
  for (std::size_t v = 0; v < nv; ++v) {
    std::uint64_t key = 0;
    for (int d = 0; d < 3; ++d) {
      const double c = std::floor((mesh.positions[v][d] - lo[d]) / h);
      key = (key << 21) | static_cast<std::uint64_t>(std::clamp(c, 0.0, double((1u << 21) - 1)));
    }
    cube[v] = key;
  }
  // Groups: vertices of one cube joined by an edge inside it.
  DisjointSets groups(nv);
  for (const Triangle& t : mesh.triangles) {
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t a = t[e], b = t[(e + 1) % 3];
      if (cube[a] != cube[b]) continue;
      groups.join(a, b);
    }
  }
  // Only vertices in some triangle form groups.
  std::vector<std::uint8_t> used(nv, 0);
  for (const Triangle& t : mesh.triangles) used[t[0]] = used[t[1]] = used[t[2]] = 1;
  std::vector<std::uint32_t> group(nv, ~0u);
  std::vector<std::uint32_t> root_group(nv, ~0u);
  std::vector<Vec3> centroid;
  std::vector<std::uint32_t> members;
  for (std::uint32_t v = 0; v < nv; ++v) {
    if (!used[v]) continue;
    const std::uint32_t r = groups.root(v);
    if (root_group[r] == ~0u) {
      root_group[r] = static_cast<std::uint32_t>(centroid.size());
      centroid.push_back({0, 0, 0});
      members.push_back(0);
    }
    const std::uint32_t g = root_group[r];
    group[v] = g;
    for (int d = 0; d < 3; ++d) centroid[g][d] += mesh.positions[v][d];
    ++members[g];
  }
  const std::size_t ng = centroid.size();
  for (std::size_t g = 0; g < ng; ++g) {
    for (int d = 0; d < 3; ++d) centroid[g][d] /= members[g];
  }
  // Representative: the member nearest the centroid (first on ties: deterministic).
  out.original_vertex.assign(ng, ~0u);
  std::vector<double> best(ng, std::numeric_limits<double>::infinity());
  for (std::uint32_t v = 0; v < nv; ++v) {
    if (group[v] == ~0u) continue;
    const std::uint32_t g = group[v];
    double d2 = 0;
    for (int d = 0; d < 3; ++d) d2 += (mesh.positions[v][d] - centroid[g][d]) * (mesh.positions[v][d] - centroid[g][d]);
    if (d2 < best[g]) {
      best[g] = d2;
      out.original_vertex[g] = v;
    }
  }
  out.mesh.positions.resize(ng);
  for (std::size_t g = 0; g < ng; ++g) out.mesh.positions[g] = mesh.positions[out.original_vertex[g]];
  // Triangles across three groups, each once (the first orientation met is kept).
  std::unordered_set<std::uint64_t> seen;
  seen.reserve(mesh.n_faces());
  for (const Triangle& t : mesh.triangles) {
    const Triangle c = {group[t[0]], group[t[1]], group[t[2]]};
    if (c[0] == c[1] || c[1] == c[2] || c[0] == c[2]) continue;
    std::array<std::uint64_t, 3> s = {c[0], c[1], c[2]};
    std::sort(s.begin(), s.end());
    if (!seen.insert((s[0] << 42) | (s[1] << 21) | s[2]).second) continue;
    out.mesh.triangles.push_back(c);
  }
  out.group = std::move(group);
  return out;
}

}  // namespace isocorr
