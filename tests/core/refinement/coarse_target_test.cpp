// The coarse copy of a dense target (coarse_target.h): when it is made, how its vertices stand
// for the target's, and a match onto a dense remeshed target run on it.
#include "isocorr/refinement/coarse_target.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "isocorr/evaluation/result_json.h"
#include "isocorr/matching/correspondence.h"
#include "isocorr/matching/matcher.h"
#include "isocorr/mesh/procedural_shapes.h"
#include "isocorr/util/vec3.h"
#include "test_pairs.h"

namespace isocorr {
namespace {

TEST(CoarseTarget, OnlyALargeTargetTwiceAsDenseAsTheSourceGetsACopy) {
  // 20000 source vertices on unit area against targets just under twice and twice as dense.
  EXPECT_EQ(coarse_target_vertices(20000, 1.0, 39999, 1.0, 100), 0u);
  EXPECT_EQ(coarse_target_vertices(20000, 1.0, 40000, 1.0, 100), 20000u);
  // Density, not count: a whole with twice a part's area and twice its vertices is as dense.
  EXPECT_EQ(coarse_target_vertices(20000, 1.0, 40000, 2.0, 100), 0u);
  // The copy has the source's density over the target's area.
  EXPECT_EQ(coarse_target_vertices(10000, 1.0, 80000, 2.0, 100), 20000u);
  // Sixteen times as dense but at most kCoarseTargetAbove vertices: no copy.
  EXPECT_EQ(coarse_target_vertices(1000, 1.0, kCoarseTargetAbove, 1.0, 10), 0u);
  EXPECT_EQ(coarse_target_vertices(1000, 1.0, 16000, 1.0, 10), 0u);
  // At least ten copy vertices a sample; no area, no copy.
  EXPECT_EQ(coarse_target_vertices(3000, 1.0, 60000, 1.0, 300), 3000u);
  EXPECT_EQ(coarse_target_vertices(2999, 1.0, 60000, 1.0, 300), 0u);
  EXPECT_EQ(coarse_target_vertices(3000, 1.0, 60000, 1.0, 301), 0u);
  EXPECT_EQ(coarse_target_vertices(3000, 0.0, 60000, 1.0, 100), 0u);
  EXPECT_EQ(coarse_target_vertices(3000, 1.0, 60000, 0.0, 100), 0u);
}

TEST(CoarseTarget, EveryTargetVertexBelongsToANearbyCopyVertexOfTheLargestComponent) {
  const TriangleMesh m = icosphere(6);  // 40962 vertices
  auto copy = make_coarse_target(m, 2562);
  ASSERT_TRUE(copy) << copy.error().message;
  const std::size_t nc = copy->mesh.n_vertices();
  EXPECT_GT(nc, 1500u);
  EXPECT_LT(nc, 5000u);
  ASSERT_EQ(copy->original_vertex.size(), nc);
  ASSERT_EQ(copy->copy_vertex.size(), m.n_vertices());
  for (std::uint32_t c = 0; c < nc; ++c) {
    // A copy vertex is a target vertex, in its own group.
    EXPECT_EQ(copy->mesh.positions[c], m.positions[copy->original_vertex[c]]);
    EXPECT_EQ(copy->copy_vertex[copy->original_vertex[c]], c);
  }
  // Groups are cubes of side sqrt(area / vertices): a member lies within a cube's diagonal.
  const double side = std::sqrt(4 * M_PI / 2562.0);
  for (std::uint32_t v = 0; v < m.n_vertices(); ++v) {
    const std::uint32_t c = copy->copy_vertex[v];
    ASSERT_LT(c, nc);
    EXPECT_TRUE(copy->graph.in_largest_component(c));
    EXPECT_LE(norm(sub(m.positions[v], copy->mesh.positions[c])), std::sqrt(3.0) * side * 1.0001) << v;
  }
}

using testing::evaluate;

TEST(CoarseTarget, ADenseRemeshedTargetIsMatchedOnItsCopyAsWellAsOnItself) {
  // The creature at level 4 (2562 vertices) onto itself remeshed at level 6 (40962, 16 times as
  // dense) in another pose: the levels share the first 2562 vertex ids at the same places.
  const testing::ShapePair pair = testing::posed_creatures(4, 0.0, 0.6, 6);
  MatchOptions options;
  options.samples = 100;
  auto prepared = prepare_pair(pair.source, pair.target, options);
  ASSERT_TRUE(prepared) << prepared.error().message;

  auto on_copy = Matcher::create(prepared->first, prepared->second, options);
  ASSERT_TRUE(on_copy) << on_copy.error().message;
  const CoarseTarget* copy = on_copy->coarse_target();
  ASSERT_NE(copy, nullptr);
  EXPECT_GT(copy->mesh.n_vertices(), 1500u);  // about the source's 2562
  EXPECT_LT(copy->mesh.n_vertices(), 5000u);
  auto r = on_copy->run();
  ASSERT_TRUE(r) << r.error().message;

  MatchOptions fine = options;
  fine.coarse_target = false;
  auto on_target = Matcher::create(prepared->first, prepared->second, fine);
  ASSERT_TRUE(on_target) << on_target.error().message;
  EXPECT_EQ(on_target->coarse_target(), nullptr);
  auto r_fine = on_target->run();
  ASSERT_TRUE(r_fine) << r_fine.error().message;
  // The result says where the stages ran: the copy's vertex count, or 0 on the target itself.
  EXPECT_EQ(r->coarse_target_vertices, copy->mesh.n_vertices());
  EXPECT_EQ(r_fine->coarse_target_vertices, 0u);
  EXPECT_EQ(to_json(*r)["adaptive_sampling"]["coarse_target"]["used"], true);
  EXPECT_EQ(to_json(*r_fine)["adaptive_sampling"]["coarse_target"]["vertices"], 0);

  const MapEvaluation ev = evaluate(pair, *r), ev_fine = evaluate(pair, *r_fine);
  EXPECT_LT(ev.D_grd, 0.03);
  EXPECT_EQ(ev.frac_err_above_0_1, 0.0);
  // About as good as the stages on the target itself (0.0214 against 0.0193 when written; seeds
  // 1-4 0.019-0.025 against 0.014-0.020): the copy's resolution is the source's.
  EXPECT_LE(ev.D_grd, ev_fine.D_grd + 0.005) << ev_fine.D_grd;
  // Every match stands at a copy vertex's target vertex, one match a vertex; the result's rows
  // and D_iso are the target's own.
  std::set<std::uint32_t> targets;
  for (const Match& m : r->matches) {
    ASSERT_LT(m.target_vertex, pair.target.n_vertices());
    EXPECT_EQ(copy->original_vertex[copy->copy_vertex[m.target_vertex]], m.target_vertex);
    targets.insert(m.target_vertex);
  }
  EXPECT_EQ(targets.size(), r->matches.size());
  EXPECT_GT(r->d_iso, 0.0);
  EXPECT_LT(r->d_iso, 2 * r_fine->d_iso);

  // The same result on one thread as on two.
  MatchOptions one = options;
  one.threads = 1;
  auto single = Matcher::create(prepared->first, prepared->second, one);
  ASSERT_TRUE(single) << single.error().message;
  auto r_one = single->run();
  ASSERT_TRUE(r_one) << r_one.error().message;
  ASSERT_EQ(r_one->matches.size(), r->matches.size());
  for (std::size_t i = 0; i < r->matches.size(); ++i) {
    EXPECT_EQ(r_one->matches[i].target_vertex, r->matches[i].target_vertex) << i;
  }
  EXPECT_EQ(r_one->d_iso, r->d_iso);
}

}  // namespace
}  // namespace isocorr
