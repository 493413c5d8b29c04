#include "isocorr/sampling/farthest_point_sampling.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "isocorr/mesh/procedural_shapes.h"

namespace isocorr {
namespace {

TEST(FarthestPointSampling, SamplesAreDistinctAndEvenlySpaced) {
  const TriangleMesh m = make_creature({.subdivisions = 4, .pose = 0.3});
  const EdgeGraph g = EdgeGraph::build(m);
  auto fps = farthest_point_sampling(g, 60);
  ASSERT_TRUE(fps);
  const auto s = fps->samples();
  EXPECT_EQ(std::set<std::uint32_t>(s.begin(), s.end()).size(), s.size());
  // Covering radius: the farthest any vertex is from its nearest sample.
  double covering = 0;
  for (std::uint32_t v = 0; v < m.n_vertices(); ++v) {
    double nearest = 1e300;
    for (std::size_t r = 0; r < s.size(); ++r) nearest = std::min<double>(nearest, fps->rows.row(r)[v]);
    covering = std::max(covering, nearest);
  }
  // FPS property: every sample was chosen at least the final covering radius away from the
  // ones before it, so no two samples are closer than that.
  for (std::size_t a = 0; a < s.size(); ++a) {
    for (std::size_t b = 0; b < a; ++b) EXPECT_GE(fps->rows.row(a)[s[b]] + 1e-5, covering);
  }
}

TEST(FarthestPointSampling, FirstSampleIsFarthestFromTheProbe) {
  const TriangleMesh m = make_creature({.subdivisions = 3});
  const EdgeGraph g = EdgeGraph::build(m);
  auto fps = farthest_point_sampling(g, 5);
  ASSERT_TRUE(fps);
  const auto far = std::max_element(fps->start_row.begin(), fps->start_row.end()) - fps->start_row.begin();
  EXPECT_EQ(fps->samples()[0], static_cast<std::uint32_t>(far));
}

TEST(FarthestPointSampling, ShorterRunIsAPrefixOfALongerOne) {
  const TriangleMesh m = torus(1.0, 0.4, 30, 12);
  const EdgeGraph g = EdgeGraph::build(m);
  auto a = farthest_point_sampling(g, 10), b = farthest_point_sampling(g, 30);
  ASSERT_TRUE(a && b);
  const auto sa = a->samples(), sb = b->samples();
  EXPECT_TRUE(std::equal(sa.begin(), sa.end(), sb.begin()));
}

TEST(FarthestPointSampling, TooManySamplesIsAnError) {
  const TriangleMesh m = icosphere(0);  // 12 vertices
  auto r = farthest_point_sampling(EdgeGraph::build(m), 13);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(r.error().message.find("only 12 vertices"), std::string::npos);
}

TEST(FarthestPointSampling, CancellationStopsIt) {
  const TriangleMesh m = icosphere(3);
  CancelToken cancel;
  cancel.cancel();
  auto r = farthest_point_sampling(EdgeGraph::build(m), 20, &cancel);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kCancelled);
}

}  // namespace
}  // namespace isocorr
