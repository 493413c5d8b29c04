#include "isocorr/matching/partiality.h"

#include "isocorr/matching/matcher.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "isocorr/mesh/edge_graph.h"
#include "isocorr/mesh/procedural_shapes.h"
#include "isocorr/sampling/farthest_point_sampling.h"
#include "test_pairs.h"

namespace isocorr {
namespace {

SurfaceOpenness openness_of(const TriangleMesh& mesh) { return surface_openness(mesh, EdgeGraph::build(mesh)); }

TEST(Partiality, AClosedSurfaceHasNoBoundary) {
  const SurfaceOpenness s = openness_of(icosphere(3));
  EXPECT_GT(s.area, 12.0);  // a unit sphere: 4 pi, a little less as a polyhedron
  EXPECT_LT(s.area, 4 * 3.1416);
  EXPECT_EQ(s.boundary_length, 0.0);
  EXPECT_EQ(s.openness, 0.0);
  EXPECT_TRUE(s.boundary_vertices.empty());
}

TEST(Partiality, AHemisphereIsOpenAndItsRimIsMeasured) {
  const auto cut = testing::cut_mesh(icosphere(4), 2, 0.5);
  const SurfaceOpenness s = openness_of(cut.part);
  // Rim of a unit hemisphere: a circle of length 2 pi, longer as the faces' zigzag; area about 2 pi.
  EXPECT_GT(s.boundary_length, 0.95 * 2 * 3.1416);
  EXPECT_LT(s.boundary_length, 1.3 * 2 * 3.1416);
  EXPECT_NEAR(s.area, 2 * 3.1416, 0.4);
  EXPECT_GT(s.openness, kOpenSurface);
  EXPECT_FALSE(s.boundary_vertices.empty());
  // Scale-invariant: the same hemisphere ten times larger.
  auto large = cut.part;
  for (auto& p : large.positions) p = {p[0] * 10, p[1] * 10, p[2] * 10};
  EXPECT_NEAR(openness_of(large).openness, s.openness, 1e-6);
}

TEST(Partiality, TheOpenShapeIsThePartEitherWay) {
  const SurfaceOpenness whole = openness_of(icosphere(3));
  const SurfaceOpenness part = openness_of(testing::cut_mesh(icosphere(3), 0, 0.6).part);
  const Partiality a = detect_partiality(part, whole, PartialMode::kAuto);
  EXPECT_EQ(a.part, PartSide::kSource);
  EXPECT_GT(a.area_ratio, 0.3);
  EXPECT_LT(a.area_ratio, 0.8);
  EXPECT_NE(a.reason.find("source"), std::string::npos);
  EXPECT_EQ(detect_partiality(whole, part, PartialMode::kAuto).part, PartSide::kTarget);
  EXPECT_EQ(detect_partiality(part, whole, PartialMode::kOff).part, PartSide::kNone);
  EXPECT_EQ(detect_partiality(whole, whole, PartialMode::kAuto).part, PartSide::kNone);
  // On: the more open shape, even when neither passes the threshold.
  const SurfaceOpenness small_whole = openness_of(icosphere(2));
  EXPECT_EQ(detect_partiality(whole, small_whole, PartialMode::kOn).part, PartSide::kTarget);
  // Two open shapes of similar area (two scans): a complete pair; one much smaller: the part.
  EXPECT_EQ(detect_partiality(part, part, PartialMode::kAuto).part, PartSide::kNone);
  const SurfaceOpenness small = openness_of(testing::cut_mesh(icosphere(3), 0, 0.25).part);
  EXPECT_EQ(detect_partiality(part, small, PartialMode::kAuto).part, PartSide::kTarget);
}

TEST(Partiality, OnlyASmallPartHasItsWholeResampled) {
  Partiality p;
  EXPECT_EQ(whole_samples_for(p, 100), 100u);  // no part
  p.part = PartSide::kSource;
  p.area_ratio = 0.6;
  EXPECT_EQ(whole_samples_for(p, 100), 100u);  // a range view, a cut of most of the body
  p.area_ratio = 0.3;
  EXPECT_EQ(whole_samples_for(p, 100), 333u);  // the whole at the part's spacing
  p.area_ratio = 0.1;
  EXPECT_EQ(whole_samples_for(p, 100), 1000u);  // a tenth of the whole: still at its spacing
  p.area_ratio = 0.01;
  EXPECT_EQ(whole_samples_for(p, 100), kMaxWholeSamples * 100);
  EXPECT_EQ(kMaxWholeSamples, 20u);  // 1 / kPartAreaMin
}

// The rows of a torus's farthest point samples, as the final matches of a map that covers it
// evenly, and the same map with the matches near one of them taken out (a hole in the map).
TEST(Partiality, AHoleInTheMapIsSeenFromTheInteriorMatchesBesideIt) {
  const TriangleMesh mesh = torus(3.0, 1.0, 72, 24);
  const EdgeGraph graph = EdgeGraph::build(mesh);
  auto fps = farthest_point_sampling(graph, 80);
  ASSERT_TRUE(fps.ok());
  const GeodesicRows& all = fps->rows;
  const std::size_t n = all.n_rows();
  const std::vector<std::uint8_t> every(n, 1);
  const InteriorGaps even = interior_gaps(all, every);
  EXPECT_EQ(even.interior, n);
  EXPECT_EQ(even.beside_gaps, 0u);
  EXPECT_EQ(interior_gaps(all, std::vector<std::uint8_t>(n, 0)).interior, 0u);

  // The matches within 2.5 spacings of sample 0 are gone (the hole's centre then lies beyond 1.5
  // spacings from every match left); the map keeps the others' rows. A match next to the hole
  // sees it, one on the far side of the torus does not.
  std::vector<float> nearest(n, kUnreachable);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t l = 0; l < n; ++l) {
      if (l != i) nearest[i] = std::min(nearest[i], all.row(i)[all.source(l)]);
    }
  }
  std::nth_element(nearest.begin(), nearest.begin() + static_cast<std::ptrdiff_t>(n / 2), nearest.end());
  const float spacing = nearest[n / 2];
  GeodesicRows holed(all.n_vertices());
  std::vector<float> to_hole;
  for (std::size_t i = 0; i < n; ++i) {
    const float d = all.row(0)[all.source(i)];
    if (d < 2.5f * spacing) continue;
    holed.append(all.source(i), all.row(i));
    to_hole.push_back(d);
  }
  ASSERT_GT(holed.n_rows(), n / 2);
  ASSERT_LT(holed.n_rows(), n - 3);
  const std::vector<std::uint8_t> holed_every(holed.n_rows(), 1);
  const InteriorGaps gaps = interior_gaps(holed, holed_every);
  EXPECT_GT(gaps.beside_gaps, 0u);
  // Only matches near the hole: flag each alone (interior = that match only).
  std::size_t near_seen = 0, far_seen = 0, near = 0, far = 0;
  for (std::size_t i = 0; i < holed.n_rows(); ++i) {
    std::vector<std::uint8_t> one(holed.n_rows(), 0);
    one[i] = 1;
    const bool seen = interior_gaps(holed, one).beside_gaps == 1;
    if (to_hole[i] < 3.5f * spacing) {
      ++near;
      near_seen += seen;
    } else if (to_hole[i] > 6.0f * spacing) {
      ++far;
      far_seen += seen;
    }
  }
  ASSERT_GT(near, 0u);
  ASSERT_GT(far, 0u);
  EXPECT_GT(near_seen, 0u);
  EXPECT_EQ(far_seen, 0u);
}

TEST(Partiality, ModesParseAndPrint) {
  for (const PartialMode m : {PartialMode::kAuto, PartialMode::kOn, PartialMode::kOff}) {
    PartialMode back = PartialMode::kOff;
    ASSERT_TRUE(parse_partial_mode(partial_mode_name(m), back));
    EXPECT_EQ(back, m);
  }
  PartialMode unused = PartialMode::kAuto;
  EXPECT_FALSE(parse_partial_mode("maybe", unused));
  EXPECT_STREQ(part_side_name(PartSide::kTarget), "target");
}

}  // namespace
}  // namespace isocorr
