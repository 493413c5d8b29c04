#include "isocorr/evaluation/evaluation.h"

#include "isocorr/matching/correspondence.h"

#include <gtest/gtest.h>

#include "test_pairs.h"

#include <cmath>
#include <filesystem>
#include <fstream>

#include "isocorr/mesh/procedural_shapes.h"

namespace isocorr {
namespace {

namespace fs = std::filesystem;

TEST(Evaluation, IdentityMapHasZeroDistortionAndZeroError) {
  const TriangleMesh m = make_creature({.subdivisions = 3});
  VertexPairs pairs;
  for (std::uint32_t v = 0; v < m.n_vertices(); v += 13) {
    pairs.source.push_back(v);
    pairs.target.push_back(v);
  }
  const GroundTruth gt = identity_ground_truth(m.n_vertices());
  auto ev = evaluate_map_on_meshes(m, m, pairs, &gt);
  ASSERT_TRUE(ev);
  EXPECT_NEAR(ev->D_iso, 0, 1e-9);
  EXPECT_NEAR(ev->D_grd, 0, 1e-9);
  EXPECT_EQ(ev->frac_err_above_0_1, 0);
  EXPECT_TRUE(ev->is_bijection);
  EXPECT_EQ(ev->curve.front(), 1.0);
}

TEST(Evaluation, ErrorsAreNormalisedGeodesicsToTheTruth) {
  // Map every sampled vertex of a sphere to its antipode: error = the full diameter (1).
  const TriangleMesh s = icosphere(3);
  VertexPairs pairs;
  GroundTruth gt = identity_ground_truth(s.n_vertices());
  for (std::uint32_t v = 0; v < 12; ++v) {
    // Icosahedron vertices come in antipodal pairs: find v's antipode.
    for (std::uint32_t u = 0; u < 12; ++u) {
      const auto& a = s.positions[v];
      const auto& b = s.positions[u];
      if (std::abs(a[0] + b[0]) + std::abs(a[1] + b[1]) + std::abs(a[2] + b[2]) < 1e-9) {
        pairs.source.push_back(v);
        pairs.target.push_back(u);
      }
    }
  }
  ASSERT_EQ(pairs.source.size(), 12u);
  auto ev = evaluate_map_on_meshes(s, s, pairs, &gt);
  ASSERT_TRUE(ev);
  EXPECT_NEAR(ev->D_grd, 1.0, 0.02);
  EXPECT_EQ(ev->frac_err_above_0_1, 1.0);
  EXPECT_NEAR(ev->D_iso, 0.0, 1e-6);  // the antipodal map is an isometry: D_iso cannot see it
}

TEST(Evaluation, UnknownTruthIsLeftOut) {
  const TriangleMesh m = icosphere(2);
  GroundTruth gt = identity_ground_truth(m.n_vertices());
  gt.target_of_source[0] = -1;
  VertexPairs pairs{{0, 1, 2}, {0, 1, 2}};
  auto ev = evaluate_map_on_meshes(m, m, pairs, &gt);
  ASSERT_TRUE(ev);
  EXPECT_EQ(ev->n_gt_known, 2u);
  EXPECT_TRUE(std::isnan(ev->errors[0]));
}

TEST(Evaluation, FilesAreReadWithClearErrors) {
  const fs::path dir = fs::temp_directory_path() / ("isocorr_eval_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "gt.txt") << "# comment\n2\n-1\n0\n";
  auto gt = read_ground_truth(dir / "gt.txt", 3, 3);
  ASSERT_TRUE(gt) << gt.error().message;
  EXPECT_EQ(gt->target_of_source, (std::vector<std::int64_t>{2, -1, 0}));
  EXPECT_FALSE(read_ground_truth(dir / "gt.txt", 4, 3));  // wrong line count
  EXPECT_FALSE(read_ground_truth(dir / "gt.txt", 3, 2));  // id out of range
  std::ofstream(dir / "pairs.txt") << "# header\n1 2\n3,4\n\n5 6 0.01\n";
  auto pairs = read_pairs(dir / "pairs.txt");
  ASSERT_TRUE(pairs);
  EXPECT_EQ(pairs->source, (std::vector<std::uint32_t>{1, 3, 5}));
  EXPECT_EQ(pairs->target, (std::vector<std::uint32_t>{2, 4, 6}));
  std::ofstream(dir / "bad.txt") << "1 x\n";
  auto bad = read_pairs(dir / "bad.txt");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find(":1:"), std::string::npos);
  ASSERT_TRUE(write_pairs(dir / "out.txt", *pairs, {"written by a test"}));
  auto again = read_pairs(dir / "out.txt");
  ASSERT_TRUE(again);
  EXPECT_EQ(again->target, pairs->target);
  const TriangleMesh m = icosphere(1);
  EXPECT_FALSE(evaluate_map_on_meshes(m, m, VertexPairs{{0}, {9999}}, nullptr));
  fs::remove_all(dir);
}

TEST(Evaluation, WhatIsAtHandGivesTheNumbersComputedFromScratch) {
  // A bent creature onto the rest pose, by a map that is off here and there: the source's rows
  // and both graphs at hand, or neither, give the same evaluation to the last bit.
  const TriangleMesh s = make_creature({.subdivisions = 3});
  const TriangleMesh t = make_creature({.subdivisions = 3, .pose = 1.0});
  VertexPairs pairs;
  for (std::uint32_t v = 0; v < s.n_vertices(); v += 17) {
    pairs.source.push_back(v);
    pairs.target.push_back(static_cast<std::uint32_t>((v * 7) % t.n_vertices()));
  }
  const GroundTruth gt = identity_ground_truth(s.n_vertices());
  const EdgeGraph gs = EdgeGraph::build(s), gt_graph = EdgeGraph::build(t);
  GeodesicRows rows(s.n_vertices());
  DijkstraWorkspace work;
  for (std::uint32_t v : pairs.source) rows.compute(gs, v, work);
  auto fresh = evaluate_map_on_meshes(s, t, pairs, &gt);
  auto reused = evaluate_map_on_meshes(s, t, pairs, &gt, 0, {.graph = &gs, .rows = &rows}, {.graph = &gt_graph});
  ASSERT_TRUE(fresh);
  ASSERT_TRUE(reused);
  EXPECT_EQ(fresh->D_iso, reused->D_iso);
  EXPECT_EQ(fresh->D_grd, reused->D_grd);
  EXPECT_EQ(fresh->d_iso, reused->d_iso);
  EXPECT_EQ(fresh->errors, reused->errors);
  EXPECT_EQ(fresh->curve, reused->curve);
}

TEST(Evaluation, RowsOrGraphsAtHandThatDoNotFitAreRefused) {
  const TriangleMesh m = make_creature({.subdivisions = 3});
  const TriangleMesh other = make_creature({.subdivisions = 2});
  const VertexPairs pairs{{0, 5, 9}, {0, 5, 9}};
  const EdgeGraph g = EdgeGraph::build(m), small = EdgeGraph::build(other);
  GeodesicRows rows(m.n_vertices());
  DijkstraWorkspace work;
  for (std::uint32_t v : {0u, 9u, 5u}) rows.compute(g, v, work);  // out of the pairs' order
  auto shuffled = evaluate_map_on_meshes(m, m, pairs, nullptr, 0, {.rows = &rows});
  ASSERT_FALSE(shuffled);
  EXPECT_NE(shuffled.error().message.find("row 1"), std::string::npos) << shuffled.error().message;
  EXPECT_FALSE(evaluate_map_on_meshes(m, m, pairs, nullptr, 0, {}, {.graph = &small}));
  GeodesicRows two(m.n_vertices());
  two.compute(g, 0, work);
  two.compute(g, 5, work);
  EXPECT_FALSE(evaluate_map_on_meshes(m, m, pairs, nullptr, 0, {.rows = &two}));
}

TEST(Evaluation, OracleIsExactOnACopyAndNeverWorseThanTheGa) {
  const auto pair = testing::posed_creatures(3, 0.0, 0.8);
  auto prepared = prepare_pair(pair.source, pair.target, testing::preparation(40));
  ASSERT_TRUE(prepared);
  MatchOptions options;
  options.samples = 40;
  options.adaptive = false;
  auto r = match_prepared(prepared->first, prepared->second, options);
  ASSERT_TRUE(r);
  const OracleMap oracle = best_bijection_onto_samples(prepared->first.samples.vertices(), prepared->second.rows,
                                                       prepared->second.diameter, pair.gt);
  EXPECT_EQ(oracle.n_gt_known, 40u);
  // Any bijection onto the same samples, the GA's included, has at least the oracle's D_grd.
  double ga = 0;
  for (std::size_t i = 0; i < 40; ++i) {
    const auto truth = static_cast<std::size_t>(pair.gt.target_of_source[prepared->first.samples.vertex(i)]);
    ga += prepared->second.rows.row(r->ga_target_samples[i])[truth] / prepared->second.diameter;
  }
  EXPECT_LE(oracle.D_grd, ga / 40 + 1e-12);
  // Source samples as targets (same mesh, identity truth): the oracle finds the identity.
  auto self = prepare_pair(pair.source, pair.source, testing::preparation(40));
  ASSERT_TRUE(self);
  const OracleMap exact = best_bijection_onto_samples(self->first.samples.vertices(), self->second.rows,
                                                      self->second.diameter, identity_ground_truth(pair.source.n_vertices()));
  EXPECT_NEAR(exact.D_grd, 0.0, 1e-9);
}

}  // namespace
}  // namespace isocorr
