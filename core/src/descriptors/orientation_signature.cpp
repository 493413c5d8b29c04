#include "isocorr/descriptors/orientation_signature.h"

#include <algorithm>
#include <cmath>

#include "isocorr/util/vec3.h"

namespace isocorr {

Vec3 distance_gradient(const TriangleMesh& mesh, const EdgeGraph& graph, const VertexNormals& normals,
                       std::span<const float> row, std::uint32_t v) {
  const Vec3& n = normals.normals[v];
  if (dot(n, n) == 0 || row[v] == kUnreachable) return {0, 0, 0};
  // Local tangent basis (e1, e2) of the normal.
  Vec3 helper = std::abs(n[0]) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
  Vec3 e1 = cross(n, helper);
  const double l1 = std::sqrt(dot(e1, e1));
  e1 = {e1[0] / l1, e1[1] / l1, e1[2] / l1};
  const Vec3 e2 = cross(n, e1);
  std::vector<std::uint32_t> ring;
  for (const auto& a : graph.neighbors(v)) {
    ring.push_back(a.vertex);
    for (const auto& b : graph.neighbors(a.vertex)) ring.push_back(b.vertex);
  }
  std::sort(ring.begin(), ring.end());
  ring.erase(std::unique(ring.begin(), ring.end()), ring.end());
  double a11 = 0, a12 = 0, a22 = 0, b1 = 0, b2 = 0;
  for (std::uint32_t u : ring) {
    if (u == v || row[u] == kUnreachable) continue;
    const Vec3 d = sub(mesh.positions[u], mesh.positions[v]);
    const double x = dot(d, e1), y = dot(d, e2);
    const double f = static_cast<double>(row[u]) - row[v];
    a11 += x * x;
    a12 += x * y;
    a22 += y * y;
    b1 += x * f;
    b2 += y * f;
  }
  const double det = a11 * a22 - a12 * a12;
  if (!(std::abs(det) > 1e-300)) return {0, 0, 0};
  const double g1 = (a22 * b1 - a12 * b2) / det, g2 = (a11 * b2 - a12 * b1) / det;
  return {g1 * e1[0] + g2 * e2[0], g1 * e1[1] + g2 * e2[1], g1 * e1[2] + g2 * e2[2]};
}

std::vector<Vec3> distance_gradients(const TriangleMesh& mesh, const EdgeGraph& graph, const VertexNormals& normals,
                                     std::span<const float> row, std::span<const std::uint32_t> at) {
  std::vector<Vec3> g(at.size());
  for (std::size_t i = 0; i < at.size(); ++i) g[i] = distance_gradient(mesh, graph, normals, row, at[i]);
  return g;
}

std::vector<float> orientation_signatures_from_gradients(const VertexNormals& normals,
                                                         const std::vector<std::span<const Vec3>>& gradients,
                                                         std::span<const std::uint32_t> at) {
  const std::size_t k = gradients.size();
  const std::size_t pairs = k * (k - 1) / 2;
  std::vector<float> out(at.size() * pairs, 0.0f);
  for (std::size_t i = 0; i < at.size(); ++i) {
    const Vec3& n = normals.normals[at[i]];
    std::size_t p = 0;
    for (std::size_t a = 0; a < k; ++a) {
      const Vec3& ga = gradients[a][i];
      const double la = std::sqrt(dot(ga, ga));
      for (std::size_t b = a + 1; b < k; ++b, ++p) {
        const Vec3& gb = gradients[b][i];
        const double lb = std::sqrt(dot(gb, gb));
        if (la == 0 || lb == 0) continue;
        out[i * pairs + p] = static_cast<float>(dot(n, cross(ga, gb)) / (la * lb));
      }
    }
  }
  return out;
}

std::vector<float> orientation_signatures(const TriangleMesh& mesh, const EdgeGraph& graph,
                                          const VertexNormals& normals,
                                          const std::vector<std::span<const float>>& landmark_rows,
                                          std::span<const std::uint32_t> at) {
  std::vector<std::vector<Vec3>> g;
  std::vector<std::span<const Vec3>> views;
  for (const auto& row : landmark_rows) g.push_back(distance_gradients(mesh, graph, normals, row, at));
  for (const auto& v : g) views.emplace_back(v);
  return orientation_signatures_from_gradients(normals, views, at);
}

}  // namespace isocorr
