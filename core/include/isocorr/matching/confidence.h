// Whether a match can be relied on, judged only from what the matcher knows (no ground truth).
//
// A wrong map of an isometric pair is rarely a distorted one: it is a symmetric flip (left and
// right limbs, or front and back, exchanged), a region matched onto the wrong limb, or, on a part,
// the part laid over the wrong region of the whole. Each leaves its own trace: a flip reverses
// the turning sense of neighbour triples (orientation.h), an ambiguous choice of phi shows as
// restarts from its finalists that end in different maps of almost equal objective, and a
// region on the wrong limb raises the distortion far above what correct maps of any pair reach.
// The thresholds sit between what correct and wrong maps of the benchmark pairs give, with
// room on both sides (docs/algorithm.md has the measurements).
#pragma once

#include <string>
#include <vector>

#include "isocorr/matching/match_result.h"

namespace isocorr {

// A map whose neighbour triples keep their turning sense less often than this is not reliable
// (correct maps: 0.8 and more; mirrored ones: below 0.5).
inline constexpr double kReliableOrientation = 0.7;
// Final D_iso (Eq. 1; each shape by its own diameter, a part and its whole both by the part's)
// above which a map is not reliable: correct maps of the benchmark pairs stay below 0.04.
inline constexpr double kReliableDistortion = 0.08;
// A restart (MatchOptions::restarts) whose objective is within kNearObjective of the kept
// run's and that ends in another map lowers the score the more, the closer it came; within
// kTiedObjective it is a tie the matcher could not break, and the map is not reliable unless
// the two agree on at least kRestartAgreement of the matches.
inline constexpr double kNearObjective = 0.05;
inline constexpr double kTiedObjective = 0.01;
inline constexpr double kRestartAgreement = 0.8;

// Fills result.confidence from the result's orientation score, D_iso, restarts and ambiguity.
// reliable is false when there is evidence of a wrong map: orientation below
// kReliableOrientation, D_iso above kReliableDistortion, a close restart that disagrees, or an
// ambiguous choice of phi that no restarts settled. score in [0, 1] multiplies one factor per
// signal (1: nothing against the map); reasons hold one sentence per factor below 1. O(restarts).
void assess_confidence(MatchResult& result);

}  // namespace isocorr
