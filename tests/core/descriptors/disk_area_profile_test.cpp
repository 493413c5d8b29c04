#include "isocorr/descriptors/disk_area_profile.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

#include "isocorr/mesh/procedural_shapes.h"
#include "isocorr/sampling/shape_preparation.h"
#include "test_pairs.h"

namespace isocorr {
namespace {

constexpr std::size_t kRadii = std::size(kDiskProfileRadii);

TEST(DiskAreaProfile, VertexAreasSumToTheSurfaceArea) {
  const TriangleMesh sphere = icosphere(5);
  const auto a = barycentric_vertex_areas(sphere);
  const double total = std::accumulate(a.begin(), a.end(), 0.0);
  EXPECT_NEAR(total, 4 * M_PI, 0.01 * 4 * M_PI);  // unit sphere, inscribed polyhedron
}

TEST(DiskAreaProfile, FollowsTheSphereFormula) {
  // On a unit sphere a geodesic disk of radius t has area 2 pi (1 - cos t).
  auto shape = prepare_shape(icosphere(5), 10);
  ASSERT_TRUE(shape) << shape.error().message;
  ASSERT_EQ(shape->sample_profiles.size(), 10 * kRadii);
  // Edge paths overestimate distances by several percent on a triangulation, so every disk
  // comes out smaller by about the same factor; single disks a few edges wide also scatter,
  // so the test looks at the mean over samples.
  std::vector<double> ratio(kRadii, 0.0);
  for (std::size_t k = 0; k < kRadii; ++k) {
    const double t = kDiskProfileRadii[k] * shape->diameter;
    const double expected = 2 * (1 - std::cos(t)) / (t * t);
    for (std::size_t i = 0; i < 10; ++i) ratio[k] += shape->sample_profiles[i * kRadii + k] / expected / 10;
    EXPECT_GT(ratio[k], 0.75) << "radius " << t;
    EXPECT_LT(ratio[k], 1.02) << "radius " << t;
  }
  for (std::size_t k = 1; k < kRadii; ++k) EXPECT_NEAR(ratio[k], ratio[0], 0.06) << "radius index " << k;
}

TEST(DiskAreaProfile, IsInvariantUnderRenumberingAndTellsPointsApart) {
  const auto pair = testing::permuted_creature(4);
  auto a = prepare_shape(pair.source, 40);
  auto b = prepare_shape(pair.target, 40);
  ASSERT_TRUE(a && b);
  // The permuted copy has the same samples (in new ids), so its profiles are identical.
  for (std::size_t i = 0; i < 40; ++i) {
    ASSERT_EQ(pair.gt.target_of_source[a->samples.vertex(i)], b->samples.vertex(i));
  }
  EXPECT_NEAR(disk_profile_mismatch(a->sample_profiles, b->sample_profiles), 0.0, 1e-6);
  // A shuffled pairing of the samples is clearly unlike.
  std::vector<float> rotated(b->sample_profiles.begin() + 7 * kRadii, b->sample_profiles.end());
  rotated.insert(rotated.end(), b->sample_profiles.begin(), b->sample_profiles.begin() + 7 * kRadii);
  EXPECT_GT(disk_profile_mismatch(a->sample_profiles, rotated), 0.02);
}

}  // namespace
}  // namespace isocorr
