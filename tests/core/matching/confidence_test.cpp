#include "isocorr/matching/confidence.h"

#include <gtest/gtest.h>

namespace isocorr {
namespace {

// A result as a correct map of a complete pair leaves it.
MatchResult good() {
  MatchResult r;
  r.orientation_used = true;
  r.orientation_score = 0.95;
  r.d_iso = 0.015;
  return r;
}

TEST(Confidence, ACorrectLookingMapIsReliable) {
  MatchResult r = good();
  assess_confidence(r);
  EXPECT_TRUE(r.confidence.reliable);
  EXPECT_EQ(r.confidence.score, 1.0);
  EXPECT_TRUE(r.confidence.reasons.empty());
}

TEST(Confidence, AMirroredMapIsNot) {
  MatchResult r = good();
  r.orientation_score = 0.3;
  assess_confidence(r);
  EXPECT_FALSE(r.confidence.reliable);
  EXPECT_EQ(r.confidence.score, 0.0);
  ASSERT_EQ(r.confidence.reasons.size(), 1u);
  EXPECT_NE(r.confidence.reasons[0].find("orientation"), std::string::npos);
}

TEST(Confidence, AHighlyDistortedMapIsNot) {
  MatchResult r = good();
  r.d_iso = 0.1;
  assess_confidence(r);
  EXPECT_FALSE(r.confidence.reliable);
  EXPECT_GT(r.confidence.score, 0.0);
  EXPECT_LT(r.confidence.score, 0.5);
}

TEST(Confidence, UnknownOrientationLowersTheScoreOnly) {
  MatchResult r = good();
  r.orientation_used = false;
  r.orientation_score = std::numeric_limits<double>::quiet_NaN();
  assess_confidence(r);
  EXPECT_TRUE(r.confidence.reliable);
  EXPECT_LT(r.confidence.score, 1.0);
  EXPECT_EQ(r.confidence.reasons.size(), 1u);
}

TEST(Confidence, ATiedRestartThatDisagreesMakesItUnreliable) {
  MatchResult r = good();
  r.restarts = {{.alternative = 0, .ga_seed = 1, .objective = 0.200, .d_iso = 0.015, .agreement = 1.0},
                {.alternative = 3, .ga_seed = 2, .objective = 0.201, .d_iso = 0.016, .agreement = 0.1}};
  r.kept_restart = 0;
  assess_confidence(r);
  EXPECT_FALSE(r.confidence.reliable);
  EXPECT_LT(r.confidence.score, 0.3);
  // The same rival further away (3%) only lowers the score; one that agrees changes nothing.
  r.restarts[1].objective = 0.206;
  assess_confidence(r);
  EXPECT_TRUE(r.confidence.reliable);
  EXPECT_LT(r.confidence.score, 1.0);
  r.restarts[1].objective = 0.201;
  r.restarts[1].agreement = 0.95;
  assess_confidence(r);
  EXPECT_TRUE(r.confidence.reliable);
  EXPECT_GT(r.confidence.score, 0.9);
}

TEST(Confidence, AnAmbiguousChoiceNoRestartSettledIsUnreliable) {
  MatchResult r = good();
  r.ambiguous_symmetry = true;
  assess_confidence(r);
  EXPECT_FALSE(r.confidence.reliable);
  EXPECT_EQ(r.confidence.score, 0.5);
}

}  // namespace
}  // namespace isocorr
