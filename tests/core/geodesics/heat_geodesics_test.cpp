#include "isocorr/geodesics/heat_geodesics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <span>
#include <thread>
#include <vector>

#include "isocorr/geodesics/distance_solver.h"
#include "isocorr/geodesics/geodesics.h"
#include "isocorr/mesh/procedural_shapes.h"
#include "isocorr/sampling/shape_preparation.h"
#include "isocorr/util/parallel.h"

namespace isocorr {
namespace {

// Mean relative error against the great-circle distance on the unit sphere, away from the
// source and its antipode (where any method has a cusp).
double sphere_error(const TriangleMesh& m, std::span<const float> row, std::uint32_t source) {
  double total = 0;
  std::size_t count = 0;
  const Vec3& s = m.positions[source];
  for (std::size_t v = 0; v < m.n_vertices(); ++v) {
    const Vec3& p = m.positions[v];
    const double c = std::clamp(s[0] * p[0] + s[1] * p[1] + s[2] * p[2], -1.0, 1.0);
    const double exact = std::acos(c);
    if (exact < 0.3 || exact > M_PI - 0.3) continue;
    total += std::abs(row[v] - exact) / exact;
    ++count;
  }
  return total / static_cast<double>(count);
}

TEST(HeatGeodesics, BeatsEdgePathsOnASphere) {
  const TriangleMesh sphere = icosphere(4);
  const EdgeGraph graph = EdgeGraph::build(sphere);
  auto heat = HeatGeodesics::build(sphere);
  ASSERT_TRUE(heat) << heat.error().message;
  std::vector<float> h(sphere.n_vertices()), d(sphere.n_vertices());
  DijkstraWorkspace work;
  for (std::uint32_t source : {0u, 17u, 1234u}) {
    (*heat)->distances(graph, source, h);
    dijkstra(graph, source, d, work);
    EXPECT_EQ(h[source], 0.0f);
    const double heat_error = sphere_error(sphere, h, source), edge_error = sphere_error(sphere, d, source);
    EXPECT_LT(heat_error, 0.03) << "source " << source;
    EXPECT_LT(heat_error, edge_error) << "source " << source;
  }
}

TEST(HeatGeodesics, IsSymmetricEnoughAndKeepsComponentsApart) {
  TriangleMesh two = icosphere(3);
  const std::size_t n = two.n_vertices();
  TriangleMesh other = icosphere(2);
  for (Vec3 p : other.positions) two.positions.push_back({p[0] + 5, p[1], p[2]});
  for (Triangle t : other.triangles) {
    two.triangles.push_back({t[0] + static_cast<std::uint32_t>(n), t[1] + static_cast<std::uint32_t>(n),
                             t[2] + static_cast<std::uint32_t>(n)});
  }
  const EdgeGraph graph = EdgeGraph::build(two);
  auto heat = HeatGeodesics::build(two);
  ASSERT_TRUE(heat);
  std::vector<float> a(two.n_vertices()), b(two.n_vertices());
  (*heat)->distances(graph, 3, a);
  (*heat)->distances(graph, 200, b);
  EXPECT_NEAR(a[200], b[3], 0.03 * a[200]);
  EXPECT_EQ(a[n + 1], kUnreachable);
  for (std::size_t v = 0; v < n; ++v) EXPECT_GE(a[v], 0.0f);
}

TEST(HeatGeodesics, ABlockOfSourcesGivesEachSourcesOwnRow) {
  // Each source's row is the same bit for bit whether it is solved alone or in a block, and
  // whichever block it shares: what makes batched callers independent of how they group.
  const TriangleMesh sphere = icosphere(3);
  const EdgeGraph graph = EdgeGraph::build(sphere);
  auto heat = HeatGeodesics::build(sphere);
  ASSERT_TRUE(heat);
  const std::size_t n = sphere.n_vertices();
  const std::vector<std::uint32_t> sources = {5, 0, 77, 300, 12, 9, 640, 41, 100, 2, 3};  // > kBlock
  std::vector<float> block(sources.size() * n);
  std::vector<std::span<float>> rows;
  for (std::size_t r = 0; r < sources.size(); ++r) rows.emplace_back(block.data() + r * n, n);
  (*heat)->distances(graph, sources, rows);
  std::vector<float> single(n);
  for (std::size_t r = 0; r < sources.size(); ++r) {
    (*heat)->distances(graph, sources[r], single);
    EXPECT_TRUE(std::equal(single.begin(), single.end(), rows[r].begin())) << "source " << sources[r];
  }
  // A shorter block (another width of the solve) gives the same rows again.
  (*heat)->distances(graph, std::span<const std::uint32_t>(sources).subspan(1, 3),
                     std::span<const std::span<float>>(rows).subspan(0, 3));
  (*heat)->distances(graph, sources[2], single);
  EXPECT_TRUE(std::equal(single.begin(), single.end(), rows[1].begin()));
}

TEST(HeatGeodesics, SolvesSplitOverThreadsGiveTheSameRowsBitForBit) {
  // The passes over the factors split the elimination tree between two threads; every entry
  // sees the same operations in the same order, so rows are identical for any thread count,
  // on one component and on several (a forest of elimination trees), alone and in blocks.
  TriangleMesh two = icosphere(4);
  const std::size_t n0 = two.n_vertices();
  const TriangleMesh other = icosphere(3);
  for (Vec3 p : other.positions) two.positions.push_back({p[0] + 5, p[1], p[2]});
  for (Triangle t : other.triangles) {
    two.triangles.push_back({t[0] + static_cast<std::uint32_t>(n0), t[1] + static_cast<std::uint32_t>(n0),
                             t[2] + static_cast<std::uint32_t>(n0)});
  }
  for (const TriangleMesh* mesh : std::vector<const TriangleMesh*>{&other, &two}) {
    const EdgeGraph graph = EdgeGraph::build(*mesh);
    auto heat = HeatGeodesics::build(*mesh);
    ASSERT_TRUE(heat);
    const std::size_t n = mesh->n_vertices();
    const std::vector<std::uint32_t> sources = {7, 0, 311, 640, 12, 99, 5, 41, 400};
    for (std::size_t width : {std::size_t{1}, std::size_t{3}, sources.size()}) {
      const auto some = std::span<const std::uint32_t>(sources).first(width);
      std::vector<float> one(width * n), many(width * n);
      std::vector<std::span<float>> rows_one, rows_many;
      for (std::size_t r = 0; r < width; ++r) {
        rows_one.emplace_back(one.data() + r * n, n);
        rows_many.emplace_back(many.data() + r * n, n);
      }
      (*heat)->distances(graph, some, rows_one, 1);
      for (unsigned threads : {2u, 0u}) {
        std::fill(many.begin(), many.end(), -1.0f);
        (*heat)->distances(graph, some, rows_many, threads);
        EXPECT_EQ(std::memcmp(one.data(), many.data(), one.size() * sizeof(float)), 0)
            << n << " vertices, " << width << " sources, " << threads << " threads";
      }
    }
  }
}

TEST(HeatGeodesics, SolvesRunningAtOnceOnTwoThreadsKeepTheirOwnWorkVectors) {
  // Two callers at once (two jobs of the daemon, a part's two runs): one solves a source at a
  // time split over two threads, the other spreads its sources over two threads as
  // DistanceSolver does. A thread waiting inside the first's split runs the second's queued
  // chunks meanwhile (parallel.h), solves of their own; every row must still be the one a
  // solve alone gives.
  const TriangleMesh mesh = icosphere(6);
  const EdgeGraph graph = EdgeGraph::build(mesh);
  auto heat = HeatGeodesics::build(mesh);
  ASSERT_TRUE(heat);
  const std::size_t n = mesh.n_vertices();
  std::vector<std::uint32_t> sources;
  for (std::uint32_t s = 0; s < 16; ++s) sources.push_back(s * 611 % static_cast<std::uint32_t>(n));
  std::vector<std::vector<float>> alone(sources.size(), std::vector<float>(n));
  for (std::size_t r = 0; r < sources.size(); ++r) (*heat)->distances(graph, sources[r], alone[r], 1);
  std::atomic<std::size_t> wrong{0};
  const auto split_solves = [&] {
    std::vector<float> row(n);
    for (std::size_t round = 0; round < 6; ++round) {
      for (std::size_t r = 0; r < sources.size(); ++r) {
        (*heat)->distances(graph, sources[r], row, 2);
        if (std::memcmp(row.data(), alone[r].data(), n * sizeof(float)) != 0) ++wrong;
      }
    }
  };
  const auto spread_solves = [&] {
    std::vector<std::vector<float>> rows(sources.size(), std::vector<float>(n));
    for (std::size_t round = 0; round < 6; ++round) {
      for (std::size_t r0 = 0; r0 < sources.size(); r0 += 2) {
        parallel_for(2, 2, [&](std::size_t b, std::size_t e) {
          for (std::size_t r = r0 + b; r < r0 + e; ++r) (*heat)->distances(graph, sources[r], rows[r], 1);
        });
      }
      for (std::size_t r = 0; r < sources.size(); ++r) {
        if (std::memcmp(rows[r].data(), alone[r].data(), n * sizeof(float)) != 0) ++wrong;
      }
    }
  };
  std::thread a(split_solves), b(spread_solves);
  a.join();
  b.join();
  EXPECT_EQ(wrong.load(), 0u);
}

TEST(DistanceSolver, ACachedCopyServesRowsItHasSeenAndDropsTheLeastRecentlyUsed) {
  const TriangleMesh sphere = icosphere(3);
  const EdgeGraph graph = EdgeGraph::build(sphere);
  for (GeodesicMethod method : {GeodesicMethod::kHeat, GeodesicMethod::kDijkstra}) {
    auto plain = DistanceSolver::create(sphere, method);
    ASSERT_TRUE(plain);
    const DistanceSolver cached = plain->cached(2);
    const std::size_t n = sphere.n_vertices();
    std::vector<float> want(n), got(n);
    const auto same = [&](std::uint32_t source) {
      plain->distances(graph, source, want);
      cached.distances(graph, source, got);
      return want == got;
    };
    EXPECT_TRUE(same(4));
    EXPECT_TRUE(same(9));
    EXPECT_TRUE(same(4));  // served
    EXPECT_EQ(cached.cache_hits(), 1u);
    EXPECT_TRUE(same(30));  // drops 9, the least recently used
    EXPECT_TRUE(same(4));   // still there
    EXPECT_EQ(cached.cache_hits(), 2u);
    EXPECT_TRUE(same(9));
    EXPECT_EQ(cached.cache_misses(), 4u);
    // Copies share one cache; the plain solver has none.
    const DistanceSolver copy = cached;
    EXPECT_TRUE(copy.cache_misses() == 4u && plain->cache_hits() == 0u);
  }
}

TEST(DistanceSolver, ACacheOfSeveralChunksKeepsEveryRowItHolds) {
  // 40 962 vertices: rows of 160 KiB, 51 to an 8 MiB chunk, so 120 rows take three chunks.
  const TriangleMesh sphere = icosphere(6);
  const EdgeGraph graph = EdgeGraph::build(sphere);
  const DistanceSolver plain;
  const DistanceSolver cached = plain.cached(120);
  const std::size_t n = sphere.n_vertices();
  std::vector<float> want(n), got(n);
  const auto same = [&](std::uint32_t source) {
    plain.distances(graph, source, want);
    cached.distances(graph, source, got);
    return want == got;
  };
  for (std::uint32_t s = 0; s < 120; ++s) EXPECT_TRUE(same(s * 300));
  EXPECT_EQ(cached.cache_misses(), 120u);
  for (std::uint32_t s = 120; s-- > 0;) EXPECT_TRUE(same(s * 300));  // every one served, 0 last
  EXPECT_EQ(cached.cache_hits(), 120u);
  // A batch of a new row and held ones: the new one takes the least recently used one's room
  // (35 700's), the others are served from their chunks.
  std::vector<std::vector<float>> rows(3, std::vector<float>(n));
  const std::uint32_t sources[3] = {40000, 0, 28 * 300};
  const std::span<float> out[3] = {rows[0], rows[1], rows[2]};
  cached.distances(graph, sources, out, 2);
  EXPECT_EQ(cached.cache_hits(), 122u);
  for (std::size_t k = 0; k < 3; ++k) {
    plain.distances(graph, sources[k], want);
    EXPECT_EQ(rows[k], want) << sources[k];
  }
  EXPECT_TRUE(same(119 * 300));  // dropped: computed again
  EXPECT_EQ(cached.cache_misses(), 122u);
}

TEST(HybridGeodesics, HeatRowsAtTheEdgePathSamplesWhereTheTwoAgree) {
  // A round sphere: the heat method is trusted; rows at the very samples edge paths chose.
  auto sphere = prepare_shape(icosphere(4), 40, nullptr, GeodesicMethod::kHybrid);
  ASSERT_TRUE(sphere) << sphere.error().message;
  ASSERT_TRUE(sphere->refinement);
  EXPECT_EQ(sphere->solver.method(), GeodesicMethod::kDijkstra);
  EXPECT_EQ(sphere->refinement->solver.method(), GeodesicMethod::kHeat);
  EXPECT_EQ(sphere->refinement->rows.sources(), sphere->rows.sources());
  EXPECT_EQ(sphere->refinement->samples.vertices(), sphere->samples.vertices());
  // The heat method's distances are shorter than edge paths (closer to pi on the unit
  // sphere) and normalised by their own largest entry.
  EXPECT_LT(sphere->refinement->diameter, sphere->diameter);
  EXPECT_NEAR(sphere->refinement->diameter, M_PI, 0.05);
  for (std::size_t i = 0; i < 40; ++i) EXPECT_LE(sphere->refinement->samples.distance(0, i), 1.0f + 1e-6f);
  // The creature's long limbs of obtuse triangles: with the cotangent weights in the heat step
  // its far field was rounding noise (distances up to 0.9 of the diameter apart from i to j
  // and from j to i); with non-negative ones the rows are symmetric and trusted.
  auto creature = prepare_shape(make_creature({.subdivisions = 4}), 40, nullptr, GeodesicMethod::kHybrid);
  ASSERT_TRUE(creature) << creature.error().message;
  ASSERT_TRUE(creature->refinement);
  EXPECT_TRUE(creature->report.warnings.empty()) << creature->report.warnings.front();
  const GeodesicRows& heat_rows = creature->refinement->rows;
  for (std::size_t i = 0; i < 40; ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      EXPECT_NEAR(heat_rows.row(i)[heat_rows.source(j)], heat_rows.row(j)[heat_rows.source(i)],
                  0.08 * creature->refinement->diameter)
          << i << " " << j;
    }
  }
  // Plain edge paths never carry heat rows.
  auto plain = prepare_shape(icosphere(3), 20, nullptr, GeodesicMethod::kDijkstra);
  ASSERT_TRUE(plain);
  EXPECT_FALSE(plain->refinement);
}

}  // namespace
}  // namespace isocorr
