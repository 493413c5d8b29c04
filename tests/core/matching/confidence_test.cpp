// The confidence of a result (confidence.h, confidence_model.h): the calibrated probability, the
// reliable flag it sets, the features it is computed from, and the reasons.
#include "isocorr/matching/confidence.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "isocorr/matching/confidence_model.h"

namespace isocorr {
namespace {

// A result as a correct map of a complete pair leaves it.
MatchResult good() {
  MatchResult r;
  r.orientation_used = true;
  r.orientation_score = 0.95;
  r.d_iso = 0.015;
  r.local_rigidity = 0.1;
  return r;
}

// A result as a correct map of a part (half the whole's area) leaves it: its two runs agree.
MatchResult good_part() {
  MatchResult r = good();
  r.d_iso = 0.02;
  r.partial.part = "source";
  r.partial.area_ratio = 0.5;
  r.partial.runs_agreement = 0.95;
  r.partial.uncovered_share = 0.45;
  r.surface_fit = 0.06;
  return r;
}

TEST(Confidence, ACorrectLookingMapIsReliable) {
  MatchResult r = good();
  assess_confidence(r);
  EXPECT_TRUE(r.confidence.reliable);
  EXPECT_GT(r.confidence.probability, 0.9);
  EXPECT_LT(r.confidence.probability, 1.0);
  EXPECT_EQ(r.confidence.score, 1.0);
  EXPECT_TRUE(r.confidence.reasons.empty());
}

TEST(Confidence, AMirroredMapIsNotAndTheReasonsSayWhy) {
  // A left-right flip turns nearly every neighbour triple (the mirror of orientation_test keeps
  // under 5% of them).
  MatchResult r = good();
  r.orientation_score = 0.05;
  assess_confidence(r);
  EXPECT_FALSE(r.confidence.reliable);
  EXPECT_LT(r.confidence.probability, kReliableProbability);
  EXPECT_EQ(r.confidence.score, 0.0);
  // The probability leads, then one sentence per signal against the map.
  ASSERT_EQ(r.confidence.reasons.size(), 2u);
  EXPECT_NE(r.confidence.reasons[0].find("estimated chance"), std::string::npos);
  EXPECT_NE(r.confidence.reasons[1].find("orientation"), std::string::npos);
}

TEST(Confidence, TheProbabilityFallsWithEachSignalAgainstTheMap) {
  MatchResult base = good_part();
  assess_confidence(base);
  const double p = base.confidence.probability;
  const auto lower = [&](auto change) {
    MatchResult r = good_part();
    change(r);
    assess_confidence(r);
    return r.confidence.probability;
  };
  EXPECT_LT(lower([](MatchResult& r) { r.orientation_score = 0.6; }), p);
  EXPECT_LT(lower([](MatchResult& r) { r.local_rigidity = 0.4; }), p);
  EXPECT_LT(lower([](MatchResult& r) { r.surface_fit = 0.15; }), p);
  // The two runs' disagreement is a sentence of an unreliable map, no input of the probability
  // (the fit left it out: docs/algorithm.md, Confidence).
  EXPECT_EQ(lower([](MatchResult& r) { r.partial.runs_agreement = 0.1; }), p);
  EXPECT_LT(lower([](MatchResult& r) {
              r.partial.interior_matches = 40;
              r.partial.gap_matches = ConfidenceFeatures::kHoleWitnesses;
            }),
            p);
  // One interior match beside a hole is no evidence (an uneven spacing can make one).
  EXPECT_EQ(lower([](MatchResult& r) {
              r.partial.interior_matches = 40;
              r.partial.gap_matches = 1;
            }),
            p);
}

TEST(Confidence, FeaturesComeFromTheResultAsDocumented) {
  MatchResult r = good_part();
  r.runner_up_gap = 0.05;
  r.restarts = {{.alternative = 0, .ga_seed = 1, .objective = 0.200, .d_iso = 0.015, .agreement = 1.0},
                {.alternative = 3, .ga_seed = 2, .objective = 0.204, .d_iso = 0.016, .agreement = 0.3},
                {.alternative = 4, .ga_seed = 3, .objective = 0.300, .d_iso = 0.020, .agreement = 0.0}};
  const ConfidenceFeatures f = confidence_features(r);
  EXPECT_DOUBLE_EQ(f.log_d_iso, std::log(0.02));
  EXPECT_DOUBLE_EQ(f.orientation, 0.95);
  EXPECT_DOUBLE_EQ(f.restart_disagreement, 0.7);  // the third run is not within 5%
  EXPECT_DOUBLE_EQ(f.log_gap, std::log(0.051));
  EXPECT_EQ(f.part, 1.0);
  EXPECT_EQ(f.area, 0.5);
  EXPECT_NEAR(f.runs_disagreement, 0.05, 1e-12);
  EXPECT_EQ(f.uncovered, 0.45);
  EXPECT_EQ(f.rigidity, 0.1);
  EXPECT_EQ(f.interior_gap, 0.0);
  EXPECT_DOUBLE_EQ(f.surface_fit, std::log(0.06));
  MatchResult holed = good_part();
  holed.partial.interior_matches = 30;
  holed.partial.gap_matches = 3;
  EXPECT_EQ(confidence_features(holed).interior_gap, 1.0);
  // A complete pair with one run and no rival of phi; an unknown orientation counts as 0.5; a
  // part's unknown rigidity as a map laid over the wrong region's.
  MatchResult c = good();
  c.orientation_score = std::numeric_limits<double>::quiet_NaN();
  c.local_rigidity = std::numeric_limits<double>::quiet_NaN();
  const ConfidenceFeatures g = confidence_features(c);
  EXPECT_EQ(g.orientation, 0.5);
  EXPECT_EQ(g.restart_disagreement, 0.0);
  EXPECT_DOUBLE_EQ(g.log_gap, std::log(1.001));
  EXPECT_EQ(g.part, 0.0);
  EXPECT_EQ(g.area, 1.0);
  EXPECT_EQ(g.runs_disagreement, 0.0);
  EXPECT_EQ(g.uncovered, 0.0);
  EXPECT_EQ(g.rigidity, 0.0);  // a complete pair's rigidity is no feature
  EXPECT_EQ(g.interior_gap, 0.0);
  c.surface_fit = 0.05;
  EXPECT_EQ(confidence_features(c).surface_fit, 0.0);  // a complete pair's surface fit is no feature
  MatchResult unknown = good_part();
  unknown.local_rigidity = std::numeric_limits<double>::quiet_NaN();
  unknown.surface_fit = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(confidence_features(unknown).rigidity, ConfidenceFeatures::kUnknownRigidity);
  EXPECT_EQ(confidence_features(unknown).surface_fit, 0.0);  // a fit a whole spacing off
  EXPECT_EQ(g.values().size(), kConfidenceFeatureNames.size());
}

TEST(Confidence, UnknownOrientationLowersTheChanceAndAMirrorIsStillSeenByItsRigidity) {
  // Orientation unknown counts as 0.5, as likely mirrored as not: the score and the reasons
  // say so, and the probability is lower than with the orientation kept.
  MatchResult known = good();
  assess_confidence(known);
  MatchResult r = good();
  r.orientation_used = false;
  r.orientation_score = std::numeric_limits<double>::quiet_NaN();
  assess_confidence(r);
  EXPECT_LT(r.confidence.score, 1.0);
  EXPECT_FALSE(r.confidence.reasons.empty());
  EXPECT_LT(r.confidence.probability, known.confidence.probability);
  // A part's mirror, without normals, still leaves no patch rigid (positions alone): no
  // rotation undoes a mirror of a curved body (FAUST's flips measure 0.40-0.41 against
  // 0.05-0.07 for the truth, docs/algorithm.md, Confidence).
  MatchResult part = good_part();
  part.orientation_used = false;
  part.orientation_score = std::numeric_limits<double>::quiet_NaN();
  part.local_rigidity = 0.4;
  assess_confidence(part);
  EXPECT_FALSE(part.confidence.reliable);
}

TEST(Confidence, ACloseRestartThatDisagreesLowersTheScoreAndIsNamed) {
  MatchResult r = good();
  r.restarts = {{.alternative = 0, .ga_seed = 1, .objective = 0.200, .d_iso = 0.015, .agreement = 1.0},
                {.alternative = 3, .ga_seed = 2, .objective = 0.201, .d_iso = 0.016, .agreement = 0.1}};
  r.kept_restart = 0;
  assess_confidence(r);
  EXPECT_LT(r.confidence.score, 0.3);
  bool named = false;
  for (const auto& reason : r.confidence.reasons) named |= reason.find("ties with the kept map") != std::string::npos;
  EXPECT_TRUE(named);
  // One that agrees changes nothing.
  r.restarts[1].agreement = 0.95;
  assess_confidence(r);
  EXPECT_GT(r.confidence.score, 0.9);
}

TEST(Confidence, LandmarksFromPhiAreJudgedByTheirOwnModel) {
  // Their D_iso is among a handful of landmarks: the more they distort, the less likely right.
  MatchResult r = good();
  r.d_iso = 0.01;
  assess_confidence(r, ConfidenceModel::kPhiLandmarks);
  const double low_distortion = r.confidence.probability;
  EXPECT_TRUE(r.confidence.reliable);
  r.d_iso = 0.2;
  assess_confidence(r, ConfidenceModel::kPhiLandmarks);
  EXPECT_LT(r.confidence.probability, low_distortion);
  EXPECT_FALSE(r.confidence.reliable);
  EXPECT_NE(right_probability(confidence_features(r), ConfidenceModel::kPhiLandmarks),
            right_probability(confidence_features(r), ConfidenceModel::kFullMatch));
}

TEST(Confidence, APartsTwoRunsThatDisagreeAreNamedWhenTheMapIsNotReliable) {
  const auto named = [](const MatchResult& r) {
    bool found = false;
    for (const auto& reason : r.confidence.reasons) found |= reason.find("two runs") != std::string::npos;
    return found;
  };
  MatchResult r = good_part();
  r.partial.runs_agreement = 0.5;
  r.partial.uncovered_share = 0.3;
  assess_confidence(r);
  ASSERT_TRUE(r.confidence.reliable);  // the second run is often right where the first was not
  EXPECT_FALSE(named(r));
  r.local_rigidity = 0.5;
  assess_confidence(r);
  ASSERT_FALSE(r.confidence.reliable);
  EXPECT_TRUE(named(r));
  // Its rigidity is named too, above kRigidPart.
  bool rigidity_named = false;
  for (const auto& reason : r.confidence.reasons) rigidity_named |= reason.find("rigidly") != std::string::npos;
  EXPECT_TRUE(rigidity_named);
  // And holes in the map, once two interior matches see them.
  const auto holes_named = [](const MatchResult& m) {
    bool found = false;
    for (const auto& reason : m.confidence.reasons) found |= reason.find("hole in the map") != std::string::npos;
    return found;
  };
  EXPECT_FALSE(holes_named(r));
  r.partial.interior_matches = 30;
  r.partial.gap_matches = 4;
  assess_confidence(r);
  EXPECT_TRUE(holes_named(r));
  // With the counts as they are.
  bool counted = false;
  for (const auto& reason : r.confidence.reasons) counted |= reason.rfind("4 of the part's 30 interior matches", 0) == 0;
  EXPECT_TRUE(counted);
}

TEST(Confidence, APartWhoseSurfaceFitsPoorlyIsLessLikelyRightAndTheReasonsSayWhy) {
  MatchResult fits = good_part();
  assess_confidence(fits);
  MatchResult off = good_part();
  off.surface_fit = 0.2;  // a fifth of a spacing off the whole's surface, as a region on the wrong side
  assess_confidence(off);
  EXPECT_LT(off.confidence.probability, fits.confidence.probability);
  // Named among the reasons once the map is not reliable (here with a doubtful rigidity too).
  off.local_rigidity = 0.4;
  assess_confidence(off);
  ASSERT_FALSE(off.confidence.reliable);
  bool named = false;
  for (const std::string& reason : off.confidence.reasons) named = named || reason.find("surface lies 0.20") != std::string::npos;
  EXPECT_TRUE(named);
  // A fit within kPoorSurfaceFit is not named.
  MatchResult close = off;
  close.surface_fit = 0.08;
  assess_confidence(close);
  for (const std::string& reason : close.confidence.reasons) EXPECT_EQ(reason.find("surface lies"), std::string::npos);
}

}  // namespace
}  // namespace isocorr
