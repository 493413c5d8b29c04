#include "isocorr/matching/distance_scale.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>

namespace isocorr {
namespace {

TEST(DistanceScale, AreaRatioMatchesTheSurfacesAreas) {
  // Target 4x the area (so distances about 2x) but a diameter only 1.8x the source's: its
  // distances normalised by its diameter are 2 / 1.8 too large.
  const ScaleChoice c = choose_distance_scale(DistanceScale::kArea, 1.0, 10.0, 4.0, 18.0);
  EXPECT_FALSE(c.fell_back);
  EXPECT_TRUE(c.warning.empty());
  EXPECT_NEAR(c.ratio, 2.0 / 1.8, 1e-12);
  EXPECT_EQ(c.used, DistanceScale::kArea);
  // The same shape: ratio exactly 1, still at the area scale.
  EXPECT_EQ(choose_distance_scale(DistanceScale::kArea, 3.0, 7.0, 3.0, 7.0).used, DistanceScale::kArea);
}

TEST(DistanceScale, DiameterIsThePapersNormalisation) {
  const ScaleChoice c = choose_distance_scale(DistanceScale::kDiameter, 1.0, 10.0, 4.0, 18.0);
  EXPECT_EQ(c.ratio, 1.0);
  EXPECT_EQ(c.used, DistanceScale::kDiameter);
  EXPECT_FALSE(c.fell_back);
}

TEST(DistanceScale, FallsBackBeyondTheLimitOrOnBadInput) {
  // Half the area at the same diameter: a factor of 0.71, beyond 1 / 1.25.
  ScaleChoice c = choose_distance_scale(DistanceScale::kArea, 2.0, 10.0, 1.0, 10.0);
  EXPECT_TRUE(c.fell_back);
  EXPECT_EQ(c.used, DistanceScale::kDiameter);
  EXPECT_EQ(c.ratio, 1.0);
  EXPECT_NE(c.warning.find("0.71"), std::string::npos) << c.warning;
  // Just inside the limit either way.
  EXPECT_FALSE(choose_distance_scale(DistanceScale::kArea, 1.0, 10.0, 1.5, 10.0).fell_back);
  EXPECT_FALSE(choose_distance_scale(DistanceScale::kArea, 1.5, 10.0, 1.0, 10.0).fell_back);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const auto& [as, ds, at, dt] : {std::array<double, 4>{0, 1, 1, 1}, {1, 0, 1, 1}, {1, 1, -1, 1}, {1, 1, 1, nan}}) {
    c = choose_distance_scale(DistanceScale::kArea, as, ds, at, dt);
    EXPECT_TRUE(c.fell_back);
    EXPECT_EQ(c.ratio, 1.0);
    EXPECT_FALSE(c.warning.empty());
  }
}

TEST(DistanceScale, NamesRoundTrip) {
  DistanceScale s = DistanceScale::kDiameter;
  ASSERT_TRUE(parse_distance_scale("area", s));
  EXPECT_EQ(s, DistanceScale::kArea);
  EXPECT_STREQ(distance_scale_name(s), "area");
  ASSERT_TRUE(parse_distance_scale("diameter", s));
  EXPECT_STREQ(distance_scale_name(s), "diameter");
  EXPECT_FALSE(parse_distance_scale("Area", s));
  EXPECT_FALSE(parse_distance_scale("", s));
}

}  // namespace
}  // namespace isocorr
