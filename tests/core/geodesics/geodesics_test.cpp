#include "isocorr/geodesics/geodesics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "isocorr/mesh/edge_graph.h"
#include "isocorr/sampling/farthest_point_sampling.h"
#include "isocorr/mesh/procedural_shapes.h"
#include "isocorr/util/random.h"

namespace isocorr {
namespace {

std::vector<TriangleMesh> family() {
  return {icosphere(3), torus(1.0, 0.3, 40, 14), make_creature({.subdivisions = 3, .pose = 0.7})};
}

TEST(Geodesics, SingleTriangleDistancesAreEdgeLengths) {
  TriangleMesh m;
  m.positions = {{0, 0, 0}, {3, 0, 0}, {0, 4, 0}};
  m.triangles = {{0, 1, 2}};
  const EdgeGraph g = EdgeGraph::build(m);
  std::vector<float> row(3);
  DijkstraWorkspace w;
  dijkstra(g, 0, row, w);
  EXPECT_FLOAT_EQ(row[0], 0);
  EXPECT_FLOAT_EQ(row[1], 3);
  EXPECT_FLOAT_EQ(row[2], 4);
  dijkstra(g, 1, row, w);
  EXPECT_FLOAT_EQ(row[2], 5);
}

TEST(Geodesics, GeodesicIsSymmetric) {
  for (const TriangleMesh& m : family()) {
    const EdgeGraph g = EdgeGraph::build(m);
    GeodesicRows rows(m.n_vertices());
    DijkstraWorkspace w;
    Rng rng(5);
    for (int k = 0; k < 12; ++k) rows.compute(g, rng.below(static_cast<std::uint32_t>(m.n_vertices())), w);
    for (std::size_t a = 0; a < rows.n_rows(); ++a) {
      for (std::size_t b = 0; b < rows.n_rows(); ++b) {
        EXPECT_NEAR(rows.row(a)[rows.source(b)], rows.row(b)[rows.source(a)], 1e-4);
      }
    }
  }
}

TEST(Geodesics, TriangleInequalityHolds) {
  for (const TriangleMesh& m : family()) {
    const EdgeGraph g = EdgeGraph::build(m);
    GeodesicRows rows(m.n_vertices());
    DijkstraWorkspace w;
    Rng rng(9);
    for (int k = 0; k < 8; ++k) rows.compute(g, rng.below(static_cast<std::uint32_t>(m.n_vertices())), w);
    for (std::size_t a = 0; a < rows.n_rows(); ++a) {
      for (std::size_t b = 0; b < rows.n_rows(); ++b) {
        const float ab = rows.row(a)[rows.source(b)];
        for (std::uint32_t v = 0; v < m.n_vertices(); v += 7) {
          EXPECT_LE(rows.row(a)[v], ab + rows.row(b)[v] + 1e-4f);
        }
      }
    }
  }
}

TEST(Geodesics, EdgeDijkstraStaysCloseToGreatCirclesOnASphere) {
  const TriangleMesh sphere = icosphere(4);
  const EdgeGraph g = EdgeGraph::build(sphere);
  auto fps = farthest_point_sampling(g, 100);
  ASSERT_TRUE(fps);
  DijkstraWorkspace w;
  const double diameter = reference_diameter(g, fps->start_row, fps->rows, w);
  const double pi = std::acos(-1.0);
  EXPECT_GE(diameter, pi * 0.97);  // chords make edge paths only slightly shorter than arcs
  EXPECT_LE(diameter, pi * 1.10);
}

TEST(Geodesics, LoweringABoundGivesTheMinimumOfFullRows) {
  // What farthest point sampling does per sample: the running minimum over several sources,
  // each lowering only where it is nearer, equals the minimum of their full rows bit for bit.
  for (const TriangleMesh& m : family()) {
    const EdgeGraph g = EdgeGraph::build(m);
    DijkstraWorkspace work;
    std::vector<float> full(g.n_vertices()), expected(g.n_vertices()), bound(g.n_vertices());
    const std::uint32_t sources[] = {0, static_cast<std::uint32_t>(g.n_vertices() / 2),
                                     static_cast<std::uint32_t>(g.n_vertices() - 1), 7};
    dijkstra(g, sources[0], expected, work);
    bound = expected;
    for (std::size_t k = 1; k < std::size(sources); ++k) {
      dijkstra(g, sources[k], full, work);
      for (std::size_t v = 0; v < full.size(); ++v) expected[v] = std::min(expected[v], full[v]);
      dijkstra_lower(g, sources[k], bound, work);
      EXPECT_EQ(bound, expected) << "after source " << k;
    }
    // A vertex whose bound is already 0 (a chosen sample) lowers nothing.
    std::vector<float> before = bound;
    dijkstra_lower(g, sources[1], bound, work);
    EXPECT_EQ(bound, before);
  }
}

TEST(Geodesics, TheBucketQueueAndTheHeapGiveTheSameRowsBitForBit) {
  // The same shape with one more, far too long triangle of its own (another component): its
  // edges would need too many buckets, so that graph searches with the heap. Distances within
  // the shape must not change by one bit.
  for (const TriangleMesh& m : {torus(1.0, 0.3, 200, 100), make_creature({.subdivisions = 5, .pose = 0.7})}) {
    TriangleMesh with_far = m;
    const auto base = static_cast<std::uint32_t>(m.n_vertices());
    with_far.positions.push_back({1e10, 0, 0});
    with_far.positions.push_back({1e10 + 1e9, 0, 0});
    with_far.positions.push_back({1e10, 1e9, 0});
    with_far.triangles.push_back({base, base + 1, base + 2});
    const EdgeGraph bucketed = EdgeGraph::build(m), heap = EdgeGraph::build(with_far);
    ASSERT_GT(bucketed.dijkstra_buckets(), 0u);
    ASSERT_EQ(heap.dijkstra_buckets(), 0u);
    DijkstraWorkspace work;
    std::vector<float> a(m.n_vertices()), b(with_far.n_vertices()), bound_a, bound_b;
    for (std::uint32_t source : {0u, base / 3, base - 1}) {
      dijkstra(bucketed, source, a, work);
      dijkstra(heap, source, b, work);
      for (std::uint32_t v = 0; v < base; ++v) ASSERT_EQ(a[v], b[v]) << "source " << source << ", vertex " << v;
      // And lowering a bound, as farthest point sampling does.
      if (bound_a.empty()) {
        bound_a = a;
        bound_b = b;
        continue;
      }
      dijkstra_lower(bucketed, (source + 17) % base, bound_a, work);
      dijkstra_lower(heap, (source + 17) % base, bound_b, work);
      for (std::uint32_t v = 0; v < base; ++v) ASSERT_EQ(bound_a[v], bound_b[v]) << v;
    }
  }
}

TEST(Geodesics, AShuffledMeshIsSearchedInBreadthFirstOrderWithTheSameDistances) {
  // A mesh whose numbering scatters neighbours (a shuffled copy, as some scanners write) keeps
  // a search order; its rows are those of the original, vertex for vertex.
  const TriangleMesh mesh = icosphere(6);
  const auto shuffled = permute_vertices(mesh, 3);
  const EdgeGraph g = EdgeGraph::build(mesh), h = EdgeGraph::build(shuffled.mesh);
  ASSERT_TRUE(h.has_search_order());
  for (std::uint32_t r = 0; r < h.n_vertices(); ++r) ASSERT_EQ(h.search_rank(h.search_vertex(r)), r);
  DijkstraWorkspace work;
  std::vector<float> a(g.n_vertices()), b(h.n_vertices());
  for (std::uint32_t source : {0u, 12345u, 40000u}) {
    dijkstra(g, source, a, work);
    dijkstra(h, shuffled.new_id[source], b, work);
    for (std::uint32_t v = 0; v < g.n_vertices(); ++v) ASSERT_NEAR(a[v], b[shuffled.new_id[v]], 1e-5f * a[v]) << v;
  }
  // The generated shapes are numbered with locality: no second copy.
  EXPECT_FALSE(EdgeGraph::build(make_creature({.subdivisions = 4})).has_search_order());
}

TEST(Geodesics, OtherComponentsAreUnreachable) {
  TriangleMesh a = icosphere(1), b = icosphere(1);
  const auto offset = static_cast<std::uint32_t>(a.n_vertices());
  for (auto p : b.positions) a.positions.push_back({p[0] + 5, p[1], p[2]});
  for (auto t : b.triangles) a.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  const EdgeGraph g = EdgeGraph::build(a);
  EXPECT_EQ(g.n_components(), 2u);
  std::vector<float> row(a.n_vertices());
  DijkstraWorkspace w;
  dijkstra(g, 0, row, w);
  EXPECT_EQ(row[offset], kUnreachable);
  EXPECT_LT(row[1], kUnreachable);
  const MeshReport r = analyze_mesh(a, g);
  EXPECT_EQ(r.n_components, 2u);
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings[0].find("largest connected component"), std::string::npos);
}

TEST(Geodesics, HolesAndNonManifoldEdgesAreCounted) {
  TriangleMesh m = icosphere(2);
  m.triangles.pop_back();  // a hole: three boundary edges
  const EdgeGraph g = EdgeGraph::build(m);
  EXPECT_EQ(g.n_boundary_edges(), 3u);
  TriangleMesh fin = icosphere(1);
  const Triangle t = fin.triangles[0];
  fin.positions.push_back({0, 0, 3});
  fin.triangles.push_back({t[0], t[1], static_cast<std::uint32_t>(fin.positions.size() - 1)});
  EXPECT_EQ(EdgeGraph::build(fin).n_nonmanifold_edges(), 1u);
}

}  // namespace
}  // namespace isocorr
