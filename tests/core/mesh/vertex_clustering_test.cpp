#include "isocorr/mesh/vertex_clustering.h"

#include <gtest/gtest.h>

#include <set>

#include "isocorr/mesh/edge_graph.h"
#include "isocorr/mesh/procedural_shapes.h"

namespace isocorr {
namespace {

TEST(VertexClustering, SmallMeshesAreKeptAsTheyAre) {
  const TriangleMesh m = icosphere(2);  // 162 vertices
  auto c = cluster_vertices(m, 500);
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->mesh.n_vertices(), m.n_vertices());
  EXPECT_EQ(c->mesh.triangles, m.triangles);
  EXPECT_EQ(c->original_vertex[7], 7u);
  EXPECT_EQ(c->group[7], 7u);
  EXPECT_FALSE(cluster_vertices(m, 0));
}

TEST(VertexClustering, CountNearTheTargetRepresentativesAreOriginalVertices) {
  const TriangleMesh m = icosphere(6);  // 40962 vertices
  auto c = cluster_vertices(m, 4000);
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_GT(c->mesh.n_vertices(), 2000u);
  EXPECT_LT(c->mesh.n_vertices(), 8000u);
  std::set<std::uint32_t> distinct(c->original_vertex.begin(), c->original_vertex.end());
  EXPECT_EQ(distinct.size(), c->mesh.n_vertices());
  for (std::size_t v = 0; v < c->mesh.n_vertices(); ++v) {
    EXPECT_EQ(c->mesh.positions[v], m.positions[c->original_vertex[v]]);
    EXPECT_EQ(c->group[c->original_vertex[v]], v);  // a representative is in its own group
  }
  // Every vertex of the sphere (all in triangles) has a group.
  ASSERT_EQ(c->group.size(), m.n_vertices());
  for (std::uint32_t g : c->group) EXPECT_LT(g, c->mesh.n_vertices());
  // Still one closed surface: every edge in exactly two triangles is not guaranteed by
  // clustering, but one component and (nearly) no boundary is.
  const EdgeGraph g = EdgeGraph::build(c->mesh);
  const MeshReport report = analyze_mesh(c->mesh, g);
  EXPECT_EQ(report.n_components, 1u);
  EXPECT_LT(report.boundary_edges, c->mesh.n_faces() / 100);
}

TEST(VertexClustering, SurfacesPassingThroughOneCubeAreNotMerged) {
  // Two unit spheres 0.02 apart: far closer than a cube (~0.1), yet they must stay apart,
  // or geodesics would jump between them.
  TriangleMesh a = icosphere(5), m = a;
  for (auto& p : a.positions) p[0] += 2.02;
  const auto offset = static_cast<std::uint32_t>(m.positions.size());
  m.positions.insert(m.positions.end(), a.positions.begin(), a.positions.end());
  for (auto t : a.triangles) m.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  auto c = cluster_vertices(m, 3000);
  ASSERT_TRUE(c) << c.error().message;
  const EdgeGraph g = EdgeGraph::build(c->mesh);
  EXPECT_EQ(analyze_mesh(c->mesh, g).n_components, 2u);
  for (const Triangle& t : c->mesh.triangles) {
    const bool first = c->original_vertex[t[0]] < offset;
    EXPECT_EQ(c->original_vertex[t[1]] < offset, first);
    EXPECT_EQ(c->original_vertex[t[2]] < offset, first);
  }
}

}  // namespace
}  // namespace isocorr
