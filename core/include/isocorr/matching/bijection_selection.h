// Choosing the initial bijection phi among near-equal alternatives (the symmetric flips the
// paper suggests tracking, Sec. 4.5), and the orientation term that keeps maps from mirroring.
//
// Geodesic distances to a few extremities cannot tell left from right, nor the front of a
// torso from its back. For each alternative phi this builds the map it leads to (the optimal
// assignment of the descriptor costs plus an orientation-mismatch term, refined by a few
// rounds of assignment against the whole current map), keeps the alternatives whose maps keep
// orientation, and, when several remain close, lets a short adaptive-sampling run and the
// geodesic-disk area profiles of the matched points decide (disk_area_profile.h): the true
// map becomes nearly isometric when the target samples may move, and matches points whose
// surroundings have the same area at every scale.
#pragma once

#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "isocorr/refinement/adaptive_sampling.h"
#include "isocorr/descriptors/disk_area_profile.h"
#include "isocorr/ga/initial_bijection.h"
#include "isocorr/matching/match_context.h"
#include "isocorr/sampling/shape_preparation.h"

namespace isocorr {

struct SelectionOptions {
  double orientation_weight = 0.05;   // lambda: weight of the orientation mismatch in costs; >= 0
  // Assignment rounds refining each alternative's map (refine_assignment); 0: the descriptor
  // assignment alone.
  std::uint32_t refinement_rounds = 3;
  double finalist_ratio = 1.2;        // finalists: score within this factor of the best; >= 1
  std::size_t max_finalists = 3;      // distinct maps only (fewer than half the matches alike)
  // Adaptive-sampling sweeps per finalist before the final choice (0: none, the refined maps
  // decide); each costs ~N distance runs per finalist. At most 100.
  std::uint32_t screening_sweeps = 0;
  // When screening is off and the finalists' unscreened scores are within ambiguity_threshold
  // of each other (the choice would be reported ambiguous), screen them after all with this
  // many sweeps (0: never). At most 100.
  std::uint32_t ambiguous_screening_sweeps = 3;
  // Finalists are ranked by screened D_iso + area_weight x disk-area profile mismatch: the
  // distances alone cannot tell a human's front from its back, the disk areas can. >= 0.
  double area_weight = 1.0;
  // A runner-up whose relative score gap is below this makes the choice ambiguous.
  double ambiguity_threshold = 0.02;
  // The alternatives are scored on the first max_samples source samples and as many target
  // samples in proportion (more when phi's pairs need them; 0: all): farthest point samples are
  // nested, so that is the sampling at N = max_samples, where the selection's settings were
  // measured, and its cost, alternatives x N^3, stops growing with N (docs/algorithm.md).
  std::size_t max_samples = 100;
};

struct CandidateScore {
  double pairs_d_iso = 0;   // D_iso of phi itself
  double map_d_iso = 0;     // Eq. 1-2 over the refined map
  double weighted_d_iso = 0;  // the same with locality weights (= map_d_iso when uniform)
  double score = 0;         // refined assignment cost (weighted D_iso + orientation term)
  double orientation = std::numeric_limits<double>::quiet_NaN();  // NaN: unknown
  double screened_d_iso = std::numeric_limits<double>::quiet_NaN();  // (weighted) after screening AS
  double screened_orientation = std::numeric_limits<double>::quiet_NaN();
  // disk_profile_mismatch of the refined map, and of the screened map (NaN: not screened).
  double area_mismatch = std::numeric_limits<double>::quiet_NaN();
  double screened_area_mismatch = std::numeric_limits<double>::quiet_NaN();
};

struct BijectionChoice {
  std::size_t chosen = 0;
  bool orientation_used = false;
  // Relative gap between the chosen candidate's final score (screened D_iso + area term) and
  // the best distinct runner-up's ((runner_up - chosen) / chosen); infinity when nothing else
  // was close enough to be screened. A small gap means a symmetric alternative fits about as well: the map may be
  // flipped (see ambiguity_threshold).
  double runner_up_gap = std::numeric_limits<double>::infinity();
  std::vector<CandidateScore> scores;  // one per candidate, in the candidates' order
  std::vector<std::vector<std::uint32_t>> maps;  // refined map of each candidate (target sample per source sample)
  std::vector<std::vector<std::uint32_t>> weighted_maps;  // the same refined with locality weights
  std::vector<std::size_t> finalists;  // candidates screened (distinct maps), best score first
  // Target vertex of every source sample in each finalist's screened map (finalists' order).
  std::vector<std::vector<std::uint32_t>> finalist_targets;
  // The finalists were screened because their unscreened scores were ambiguous
  // (SelectionOptions::ambiguous_screening_sweeps).
  bool screened_because_ambiguous = false;
};

// Orientation mismatch between every source and target sample for landmarks phi:
// lambda * mean over landmark pairs of min(|sigma_s|, |sigma_t|) [signs differ] (see
// orientation_signature.h). N x M row-major (M target samples); empty when either
// orientation is not trusted.
std::vector<double> orientation_mismatch_cost(const PreparedShape& source, const PreparedShape& target,
                                              const std::vector<SamplePair>& phi, double weight);

struct AssignmentRefinementOptions {
  // Each source sample i may go only to the nearest this many target samples of its current
  // image pi[i] (by the target's distances from pi[i]; ties: the lower index; pi[i] is always
  // among them), the others not at all; 0, or at least M: any. A cost that is computed has the
  // value it has without the limit, so the limit changes the result only when a far target
  // would have won.
  std::size_t max_targets_per_match = 0;
  unsigned threads = 1;  // threads for the costs (0: one per hardware thread); the result does not depend on it
};

// Rounds of: cost(i, j) = mean_l |D_s(i, l) - D_t(j, pi[l])| + extra(i, j), pi = optimal
// assignment of that cost (one-to-one into the M >= N target samples; extra_cost N x M). Stops
// early when pi no longer changes. O(rounds N^2 K + rounds N M log K) for the costs (K = M, or
// options.max_targets_per_match when smaller; O(M N) floats of scratch when it is), plus the
// assignment's O(N^2 M) at worst.
// `weights` (locality_weights.h; empty: uniform) makes the mean a weighted one.
std::vector<std::uint32_t> refine_assignment(const SampleSet& source, const SampleSet& target,
                                             std::vector<std::uint32_t> pi,
                                             std::span<const double> extra_cost, std::uint32_t rounds,
                                             std::span<const float> weights = {},
                                             const AssignmentRefinementOptions& options = {});

// What phi is chosen among, and on what.
struct SelectionInput {
  const SampleSet& source;
  const SampleSet& target;  // at the matching scale (distance_scale.h)
  const std::vector<BijectionCandidate>& candidates;  // the alternatives of phi; non-empty
  // The shapes the sample sets belong to; null (sample sets alone): no orientation, no
  // screening, the lowest refined score wins.
  const PreparedShape* source_shape = nullptr;
  const PreparedShape* target_shape = nullptr;
};

// Chooses among the input's candidates. The context gives tau, the locality weights' sigma, the
// target's scale factor, the threads and the stop request; the screening runs are adaptive
// sampling with `screening` for the sweeps the selection options ask. The maps (maps,
// weighted_maps, finalist_targets) cover the samples scored: the first K of the source's, K =
// max(options.max_samples, 1 + phi's largest source index) or all, into the target's first
// ones (indices unchanged). O(alternatives K^3) plus O(N^2) for the subsets, plus the screening
// runs; never fails (a stop request leaves the choice partly screened: the caller checks the
// context's cancel token). No progress events.
BijectionChoice choose_bijection(const SelectionInput& input, const SelectionOptions& options,
                                 const AdaptiveSamplingOptions& screening, const MatchContext& context);

}  // namespace isocorr
