// What a caller asks of a match: every setting of every stage, with its default. The one place
// of each default; validate_options is the one place of their ranges. Why a default has its
// value (the benchmark figures) is in docs/algorithm.md.
#pragma once

#include <cstdint>
#include <vector>

#include "isocorr/refinement/adaptive_sampling.h"
#include "isocorr/matching/bijection_selection.h"
#include "isocorr/matching/distance_scale.h"
#include "isocorr/geodesics/distance_solver.h"
#include "isocorr/ga/genetic_algorithm.h"
#include "isocorr/ga/initial_bijection.h"
#include "isocorr/matching/partiality.h"
#include "isocorr/util/status.h"

namespace isocorr {

struct MatchOptions {
  std::size_t samples = 100;       // N, evenly spaced samples per shape; 3 to 5000
  std::uint64_t seed = 1;          // every random choice derives from it
  bool adaptive = true;            // re-assignment and adaptive sampling after the GA (needs meshes)

  // Shared by several stages (the matcher hands them on in one MatchContext).
  double tau = 0.125;              // descriptor compatibility threshold (paper Sec. 4.3); > 0
  // sigma of the locality weights (locality_weights.h) of phi's scores, the GA's polishing and
  // adaptive sampling, normalised geodesic units; 0 weighs all sample pairs alike (Eq. 2).
  double locality = 0.2;
  unsigned threads = 0;            // 0 = one per hardware thread; results do not depend on it
  // How the two shapes' distances are compared (distance_scale.h): kArea rescales the target's
  // so both surfaces have the same area, for phi, the GA and adaptive sampling (the reported
  // D_iso stays the paper's, each shape by its own diameter); kDiameter is the paper's.
  DistanceScale distance_scale = DistanceScale::kArea;
  // Partial matching (partiality.h): when one shape is a part of the other, their distances
  // are compared in mesh units (distance_scale.h kUnits), not by the area or diameter a part
  // does not share with its whole.
  PartialMode partial = PartialMode::kAuto;

  // The stages, in order, each with its own options.
  InitialBijectionOptions initial;  // phi: the extremities' small GA and its alternatives
  SelectionOptions selection;       // choosing phi among its alternatives
  // The GA over all samples; population 0 = 10 N; max_generations 0 = ga_generations' choice.
  GaOptions ga{.max_generations = 0};
  std::uint32_t refinement_rounds = 5;  // assignment rounds polishing the GA's elite (0: off)
  // Before adaptive sampling, re-assign all matches at once onto about candidate_factor x N
  // evenly spread target vertices (candidate_refinement.h), at most candidate_rounds times.
  // candidate_factor 0: off (the GA's target samples go to adaptive sampling). At most 16 / 100.
  std::uint32_t candidate_factor = 2;
  std::uint32_t candidate_rounds = 5;
  AdaptiveSamplingOptions adaptive_sampling;
  // Adaptive sampling in stages: one run per sigma listed here (0: all pairs alike, Eq. 5 as in
  // the paper), each from where the last stopped, then the final run with `locality`. At most
  // 8; empty: the final run only.
  std::vector<double> adaptive_stages;
  // Re-assignment then adaptive sampling, this many times (1 to 10).
  std::uint32_t adaptive_cycles = 2;
  // On a target at least twice as dense as the source (coarse_target.h), re-assignment and
  // adaptive sampling run on a copy of the target at the source's density and the final
  // matches are lifted back to its vertices; false: always on the target itself.
  bool coarse_target = true;
  // Restarts: when the choice of phi is ambiguous (its runner-up within the selection's
  // ambiguity threshold), the GA runs from each of up to `restarts` starts — the chosen phi,
  // then the other finalists in rank order, then the chosen phi again — each from its own
  // derived seed, followed by re-assignment and `restart_sweeps` sweeps of adaptive sampling;
  // the start with the lowest objective (the locality-weighted D_iso plus the selection's area
  // term) is kept and completed, and how far the runs agree goes into the result's confidence.
  // restart_always: every pair, not only ambiguous ones. restarts 1 to 16 (1: a single run);
  // restart_sweeps 1 to 100.
  std::uint32_t restarts = 3;
  std::uint32_t restart_sweeps = 5;
  bool restart_always = false;
  double outlier_factor = 0;       // > 0: mark matches with d_iso above this x the mean; 0 keeps
                                   // every match unmarked (kDropOutliersFactor: what asking for
                                   // outliers without a factor means)

  // Used by match_meshes / prepare_pair callers: which distances each shape is prepared with.
  GeodesicMethod geodesics = GeodesicMethod::kHybrid;
  // Landmarks only: stop after the initial bijection (its alternatives resolved as usual) and
  // return its extremity samples, each matched as in the chosen alternative's refined map
  // (usually phi itself); no GA, no adaptive sampling. Large meshes: on coarse copies
  // (prepare_landmark_shape), ids still the meshes' own.
  bool landmarks_only = false;
};

// The outlier factor of a caller who asks for outliers to be marked (or dropped) without giving
// one: the author's code's 3.
inline constexpr double kDropOutliersFactor = 3.0;

// Checks every option's range; kInvalidArgument naming the option and the range. O(1).
Status validate_options(const MatchOptions& options);

// Generations the GA over all samples may run: options.ga.max_generations when set, else
// kGenerationsBeforeAdaptive when adaptive sampling (with its re-assignment onto candidates)
// follows, and GaOptions{}.max_generations (the paper's rules alone, in practice) when the GA's
// map is the answer. Why 60: docs/algorithm.md, "GA length".
inline constexpr std::uint32_t kGenerationsBeforeAdaptive = 60;
std::uint32_t ga_generations(const MatchOptions& options);

// A part's landmarks come from a full match of the pair (matcher.h), landmarks' fast path: with
// at most this many starts (restarts) and cycles of re-assignment and adaptive sampling, whatever
// a full match would use. Both are ranked or refined by the objective, which on a part decides
// near ties either way; measured, they changed which landmark sets are right both ways and no
// more often for the better, and took about a fifth of its time (docs/algorithm.md, Landmarks).
inline constexpr std::uint32_t kPartLandmarkRestarts = 1;
inline constexpr std::uint32_t kPartLandmarkCycles = 1;

}  // namespace isocorr
