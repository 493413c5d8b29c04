#include "isocorr/matching/confidence.h"

#include "isocorr/matching/confidence_model.h"
#include "isocorr/matching/orientation_consistency.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace isocorr {
namespace {

double clamp01(double x) { return std::clamp(x, 0.0, 1.0); }

std::string format(const char* pattern, double a, double b = 0) {
  char text[240];
  std::snprintf(text, sizeof text, pattern, a, b);
  return text;
}

}  // namespace

void assess_confidence(MatchResult& r, ConfidenceModel model) {
  Confidence c;
  // Orientation: 1 at 0.9 and above, 0 at 0.5 (as likely mirrored as not).
  if (!r.orientation_used || std::isnan(r.orientation_score)) {
    c.score *= 0.8;
    c.reasons.push_back("orientation unknown (a mesh without a trusted inside and outside): a left-right mirrored map "
                        "cannot be ruled out");
  } else {
    const double o = r.orientation_score;
    const double f = clamp01((o - 0.5) / 0.4);
    if (f < 1) {
      c.score *= f;
      c.reasons.push_back(format("orientation kept by %.0f%% of neighbour triples (correct maps keep 80%% and more)",
                                 100 * o));
    }
  }
  // Distortion: 1 up to 0.03, 0 at 2 x kHighDistortion.
  {
    const double f = clamp01((2 * kHighDistortion - r.d_iso) / (2 * kHighDistortion - 0.03));
    if (f < 1) {
      c.score *= f;
      c.reasons.push_back(format("distortion D_iso %.3f (correct maps stay below 0.04)", r.d_iso));
    }
  }
  // Restarts: every other run that came near the kept one's objective and ended elsewhere.
  if (r.restarts.size() > 1) {
    const double kept = r.restarts[r.kept_restart].objective;
    double worst = 1;
    const RestartRun* tie = nullptr;
    for (std::size_t k = 0; k < r.restarts.size(); ++k) {
      const RestartRun& run = r.restarts[k];
      if (k == r.kept_restart || !(kept > 0)) continue;
      const double gap = (run.objective - kept) / kept;
      if (!(gap <= kNearObjective)) continue;
      const double closeness = 1 - std::max(0.0, gap) / kNearObjective;
      worst = std::min(worst, 1 - (1 - run.agreement) * closeness);
      if (gap <= kTiedObjective && run.agreement < kRestartAgreement && (!tie || run.agreement < tie->agreement)) {
        tie = &run;
      }
    }
    if (worst < 1) {
      c.score *= worst;
      if (!tie) {
        c.reasons.push_back("a restart from another initial bijection came within 5% of the kept map's objective with "
                            "a different map");
      }
    }
    if (tie) {
      c.reasons.push_back(format("a restart from another initial bijection ties with the kept map (objective within "
                                 "%.1f%%) but agrees with it on only %.0f%% of the matches",
                                 100 * (tie->objective - kept) / kept, 100 * tie->agreement));
    }
  } else if (r.ambiguous_symmetry) {
    c.score *= 0.5;
    c.reasons.push_back("the choice of the initial bijection was ambiguous and no restarts settled it (restarts 1)");
  }
  c.score = clamp01(c.score);
  c.probability = right_probability(confidence_features(r), model);
  if (r.orientation_used && r.orientation_score < kReversedBelow) {
    // A map that reverses orientation is a mirror (the matcher warns so). The selection keeps
    // orientation, so the labelled runs the model was fitted on hold hardly any: its chance is
    // not extrapolated from them but bounded by the share of triples the map keeps.
    c.probability = std::min(c.probability, r.orientation_score);
  }
  c.reliable = c.probability >= kReliableProbability;
  if (!c.reliable) {
    c.reasons.insert(c.reasons.begin(),
                     format("estimated chance that 90%% of the matches lie within 0.1 of the truth: %.0f%%",
                            100 * c.probability));
    // A part matched twice: its two runs disagree often when the second one is right (the first
    // is the one it replaces), so this is a sentence of an unreliable map, not a factor.
    if (!std::isnan(r.partial.runs_agreement) && r.partial.runs_agreement < kRestartAgreement) {
      c.reasons.push_back(format("the part's two runs (its whole sampled two ways) agree on only %.0f%% of the matches",
                                 100 * r.partial.runs_agreement));
    }
    if (r.partial.gap_matches >= ConfidenceFeatures::kHoleWitnesses) {
      // format() passes doubles: counts are printed as whole numbers of them.
      c.reasons.push_back(format("%.0f of the part's %.0f interior matches have a hole in the map beside them (a region "
                                 "placed elsewhere leaves one)",
                                 r.partial.gap_matches, r.partial.interior_matches));
    }
    if (r.partial.part != "none" && r.local_rigidity > kRigidPart) {
      c.reasons.push_back(format("the map's small patches are far from moving rigidly (local rigidity %.2f; right maps "
                                 "of parts mostly stay below %.2f)",
                                 r.local_rigidity, kRigidPart));
    }
    if (r.partial.part != "none" && r.surface_fit > kPoorSurfaceFit) {
      c.reasons.push_back(format("the part's surface lies %.2f sample spacings off the whole's where the map puts it "
                                 "(right maps of parts mostly fit within %.2f)",
                                 r.surface_fit, kPoorSurfaceFit));
    }
  }
  r.confidence = std::move(c);
}

}  // namespace isocorr
