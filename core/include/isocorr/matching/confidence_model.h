// The calibrated probability that a match is right: a logistic model of "at least 90% of the
// matches lie within 0.1 of the truth" on signals the matcher has without ground truth.
//
// The signals are the features below, each computed from a MatchResult here and nowhere else
// (the JSON result carries them, and bench/fit_confidence.py fits the model on the JSON of
// labelled runs: generated partial pairs and complete pairs that no reported figure comes
// from, cross-validated by subject). The fitted coefficients live in confidence_model.cpp,
// nowhere else; docs/algorithm.md (Confidence) says how and on what they were fitted.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "isocorr/matching/match_result.h"

namespace isocorr {

// The model's inputs, in the order of kConfidenceFeatureNames.
struct ConfidenceFeatures {
  double log_d_iso = 0;           // log of the final D_iso (floored at 1e-4): a wrong region distorts
  double orientation = 0.5;       // share of neighbour triples kept; 0.5 when unknown (a mirror flips them)
  double restart_disagreement = 0;  // 1 - least agreement of a restart within 5% of the kept objective
  double log_gap = 0;             // log(min(phi's runner-up gap, 1) + 0.001): a symmetric rival of phi
  double part = 0;                // 1 when one shape is a part of the other
  double area = 1;                // the part's share of the whole's area (1 for a complete pair)
  double runs_disagreement = 0;   // a part's two runs: 1 - their agreement (0 with one run)
  double uncovered = 0;           // a part: share of the whole's samples no match lies near (0 complete)
  // A part: its map's local rigidity residual (local_rigidity.h); 0 for a complete pair, whose
  // wrong maps are flips (orientation) and whose right maps of strongly bent poses leave
  // patches across joints at N = 100 as non-rigid as a misplaced part's (0.31-0.34).
  double rigidity = 0;
  // A part: 1 when at least kHoleWitnesses of the matches deep in the part have a hole in the
  // map beside them (PartialReport::gap_matches): a misplaced region leaves a hole where it
  // belongs, which the interior matches around it see; one alone may be an uneven spacing. 0
  // otherwise and for a complete pair.
  double interior_gap = 0;
  static constexpr std::uint32_t kHoleWitnesses = 2;
  // A part: the log of its map's surface fit (surface_fit.h; floored at kSurfaceFitFloor): a
  // region laid on the wrong side of a body fits the whole's surface worse than the truth, though
  // its distances and rigidity may tie. 0 (a fit a whole spacing off) when unknown, so that an
  // unknown does not pass for a right map; 0 for a complete pair.
  double surface_fit = 0;
  static constexpr double kSurfaceFitFloor = 1e-3;

  // The rigidity of a part's map whose positions or patches are unknown: that of a map laid over
  // the wrong region (local_rigidity.h), so that an unknown does not pass for a right map.
  static constexpr double kUnknownRigidity = 0.5;

  std::array<double, 11> values() const {
    return {log_d_iso, orientation, restart_disagreement, log_gap, part, area, runs_disagreement, uncovered, rigidity,
            interior_gap, surface_fit};
  }
};

inline constexpr std::array<std::string_view, 11> kConfidenceFeatureNames = {
    "log_d_iso", "orientation", "restart_disagreement", "log_gap", "part", "area", "runs_disagreement", "uncovered",
    "rigidity", "interior_gap", "surface_fit"};

// Which fitted model a result is judged by: a full match (GA and adaptive sampling; a part's
// landmarks come from one), or landmarks from phi alone (a complete pair's), whose D_iso is
// among the few landmarks and whose map saw no GA.
enum class ConfidenceModel { kFullMatch, kPhiLandmarks };

// A map is reliable when its probability is at least this.
inline constexpr double kReliableProbability = 0.5;

// The features of a finished result (its d_iso, orientation, restarts, runner_up_gap, partial
// report). O(restarts).
ConfidenceFeatures confidence_features(const MatchResult& result);

// The model's probability in (0, 1) for these features: 1 / (1 + exp(-(b0 + w . x))). O(1).
double right_probability(const ConfidenceFeatures& features, ConfidenceModel model = ConfidenceModel::kFullMatch);

}  // namespace isocorr
