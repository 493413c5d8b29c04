// Whether a match can be relied on, judged only from what the matcher knows (no ground truth).
//
// A wrong map of an isometric pair is rarely a distorted one: it is a symmetric flip (left and
// right limbs, or front and back, exchanged), a region matched onto the wrong limb, or, on a part,
// the part laid over the wrong region of the whole. Each leaves its own trace: a flip reverses
// the turning sense of neighbour triples (orientation.h), an ambiguous choice of phi shows as
// restarts from its finalists that end in different maps of almost equal objective, and a
// region on the wrong limb raises the distortion far above what correct maps of any pair reach.
// Whether a map is reliable is the calibrated probability of confidence_model.h; the signals
// below make the score and the reasons, which say what speaks against a map.
#pragma once

#include <string>
#include <vector>

#include "isocorr/matching/confidence_model.h"
#include "isocorr/matching/match_result.h"

namespace isocorr {

// Final D_iso (Eq. 1; each shape by its own diameter, a part and its whole both by the part's)
// at twice which the distortion factor of the score reaches 0: correct maps of the benchmark
// pairs stay below 0.04. Set on the dev pairs (docs/algorithm.md, Confidence); it shapes the
// score and its reasons only, never `reliable`.
inline constexpr double kHighDistortion = 0.08;
// A restart (MatchOptions::restarts) whose objective is within kNearObjective of the kept
// run's and that ends in another map lowers the score the more, the closer it came; within
// kTiedObjective it is a tie the matcher could not break, reported unless the two agree on at
// least kRestartAgreement of the matches (a part's two runs are named below the same share).
inline constexpr double kNearObjective = 0.05;
inline constexpr double kTiedObjective = 0.01;
inline constexpr double kRestartAgreement = 0.8;
// A part's map whose local rigidity (local_rigidity.h) is above this is named among the reasons
// of an unreliable map: on the confidence's training runs only (docs/algorithm.md, Confidence;
// no reported pair) 18% of the right part maps and 84% of the wrong ones lie above it, the round
// value between their medians (0.18, 0.34). A sentence, not a factor of the score or an input of
// the probability.
inline constexpr double kRigidPart = 0.25;
// Likewise a part's map whose surface fit (surface_fit.h, in sample spacings) is above this: on
// the same training runs 12% of the right part maps and 64% of the wrong ones, the round value
// between their medians (0.076, 0.113). A sentence only.
inline constexpr double kPoorSurfaceFit = 0.1;

// Fills result.confidence: probability from confidence_model.h (by `model`), reliable = probability >=
// kReliableProbability; score in [0, 1] multiplies one factor per signal (orientation, D_iso,
// close restarts that disagree, an unsettled ambiguous phi; 1: nothing against the map);
// reasons hold one sentence per factor below 1; when the map is not reliable they are led by
// the probability and end with a part's two runs, if they agree on under kRestartAgreement, and
// its rigidity, if above kRigidPart, and its surface fit, if above kPoorSurfaceFit. O(restarts).
void assess_confidence(MatchResult& result, ConfidenceModel model = ConfidenceModel::kFullMatch);

}  // namespace isocorr
