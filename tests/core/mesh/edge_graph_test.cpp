// The edge graph: unique undirected edges with Euclidean lengths, components by size, boundary
// and non-manifold edges counted.
#include "isocorr/mesh/edge_graph.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <utility>

#include "isocorr/mesh/procedural_shapes.h"
#include "test_pairs.h"

namespace isocorr {
namespace {

using testing::tetrahedron;

TEST(EdgeGraph, AClosedTetrahedronHasSixEdgesOfTheirEuclideanLength) {
  const EdgeGraph g = EdgeGraph::build(tetrahedron());
  EXPECT_EQ(g.n_vertices(), 4u);
  EXPECT_EQ(g.n_edges(), 6u);
  EXPECT_EQ(g.n_boundary_edges(), 0u);
  EXPECT_EQ(g.n_nonmanifold_edges(), 0u);
  EXPECT_EQ(g.n_components(), 1u);
  for (std::uint32_t v = 0; v < 4; ++v) {
    ASSERT_EQ(g.neighbors(v).size(), 3u);
    for (const auto& n : g.neighbors(v)) {
      const bool from_origin = v == 0 || n.vertex == 0;
      EXPECT_NEAR(n.length, from_origin ? 1.0 : std::sqrt(2.0), 1e-6);
    }
  }
}

TEST(EdgeGraph, ComponentsAreLabelledLargestFirst) {
  TriangleMesh m = tetrahedron();
  // A lone triangle, away from the tetrahedron: a second, smaller component with 3 boundary edges.
  m.positions.insert(m.positions.end(), {{5, 0, 0}, {6, 0, 0}, {5, 1, 0}});
  m.triangles.push_back({4, 5, 6});
  const EdgeGraph g = EdgeGraph::build(m);
  EXPECT_EQ(g.n_components(), 2u);
  EXPECT_EQ(g.component_size(0), 4u);
  EXPECT_EQ(g.component_size(1), 3u);
  EXPECT_TRUE(g.in_largest_component(0));
  EXPECT_FALSE(g.in_largest_component(5));
  EXPECT_EQ(g.n_boundary_edges(), 3u);
  // The lone triangle's three sides, as (low id, high id) in ascending order.
  const std::vector<std::pair<std::uint32_t, std::uint32_t>> sides = {{4, 5}, {4, 6}, {5, 6}};
  EXPECT_EQ(g.boundary_edges(), sides);
}

TEST(EdgeGraph, AnEdgeOfThreeFacesIsNonManifold) {
  TriangleMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}};
  m.triangles = {{0, 1, 2}, {0, 1, 3}, {0, 1, 4}};
  const EdgeGraph g = EdgeGraph::build(m);
  EXPECT_EQ(g.n_nonmanifold_edges(), 1u);
  EXPECT_EQ(g.n_boundary_edges(), 6u);
  EXPECT_EQ(g.n_edges(), 7u);
}

TEST(EdgeGraph, TheReportNamesWhatTheGraphFound) {
  TriangleMesh m = tetrahedron();
  m.positions.insert(m.positions.end(), {{5, 0, 0}, {6, 0, 0}, {5, 1, 0}});
  m.triangles.push_back({4, 5, 6});
  const EdgeGraph g = EdgeGraph::build(m);
  const MeshReport r = analyze_mesh(m, g);
  EXPECT_EQ(r.n_vertices, 7u);
  EXPECT_EQ(r.n_components, 2u);
  EXPECT_EQ(r.largest_component_size, 4u);
  EXPECT_EQ(r.boundary_edges, 3u);
  EXPECT_FALSE(r.warnings.empty());
}

TEST(EdgeGraph, EveryCreatureEdgeIsSharedByTwoFaces) {
  const TriangleMesh m = make_creature({.subdivisions = 3});
  const EdgeGraph g = EdgeGraph::build(m);
  EXPECT_EQ(g.n_boundary_edges(), 0u);
  EXPECT_EQ(g.n_nonmanifold_edges(), 0u);
  EXPECT_EQ(3 * m.n_faces(), 2 * g.n_edges());  // closed: each edge in two faces
}

TEST(EdgeGraph, NeighbourListsHoldEachFaceSideOnceInAscendingOrder) {
  // A vertex-permuted creature (ids far apart along every edge): each list is strictly
  // ascending, and the lists hold exactly the faces' sides, both ways.
  const TriangleMesh m = permute_vertices(make_creature({.subdivisions = 3}), 11).mesh;
  const EdgeGraph g = EdgeGraph::build(m);
  std::set<std::pair<std::uint32_t, std::uint32_t>> sides;
  for (const Triangle& t : m.triangles) {
    for (std::size_t c = 0; c < 3; ++c) {
      sides.insert({t[c], t[(c + 1) % 3]});
      sides.insert({t[(c + 1) % 3], t[c]});
    }
  }
  std::size_t listed = 0;
  for (std::uint32_t v = 0; v < m.n_vertices(); ++v) {
    const auto nbs = g.neighbors(v);
    for (std::size_t k = 0; k < nbs.size(); ++k) {
      if (k > 0) {
        EXPECT_LT(nbs[k - 1].vertex, nbs[k].vertex) << "vertex " << v;
      }
      EXPECT_TRUE(sides.count({v, nbs[k].vertex})) << v << " - " << nbs[k].vertex;
    }
    listed += nbs.size();
  }
  EXPECT_EQ(listed, sides.size());
}

}  // namespace
}  // namespace isocorr
