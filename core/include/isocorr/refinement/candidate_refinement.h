// Global re-assignment of the matched target samples onto a finer set of candidate vertices,
// between the GA (whose map can only use the N target samples) and adaptive sampling.
//
// The GA's errors are coherent: where the target's samples lie half a spacing from the images
// of the source's, a whole region of the map is shifted, and adaptive sampling, which moves one
// sample at a time against locality-weighted distances, barely resists such a shift. One linear
// assignment of all N matches onto M > N evenly spread candidates moves whole regions at once
// (what it measured: docs/algorithm.md).
#pragma once

#include <cstdint>
#include <span>

#include "isocorr/geodesics/distance_solver.h"
#include "isocorr/mesh/edge_graph.h"
#include "isocorr/geodesics/geodesics.h"
#include "isocorr/util/progress.h"
#include "isocorr/sampling/sample_set.h"
#include "isocorr/util/stage_context.h"
#include "isocorr/util/status.h"

namespace isocorr {

struct CandidateRefinementStats {
  std::uint32_t rounds = 0;  // assignment rounds solved
  std::uint32_t moves = 0;   // matches moved, summed over the rounds
};

// What a re-assignment works on. `candidates`: distinct target vertex ids; those unreachable from
// the matches are ignored, the matches' own vertices are always candidates.
struct CandidateRefinementInput {
  const SampleSet& source;         // the source samples' normalised distances (N x N)
  const EdgeGraph& target_graph;
  double target_diameter = 1;      // divides target distances (mesh units) to compare them; > 0
  std::span<const std::uint32_t> candidates;
  const DistanceSolver* solver = nullptr;  // where moved matches' rows come from; null: Dijkstra
  std::span<const float> weights = {};     // N x N locality weights (locality_weights.h); empty: uniform
};

struct CandidateRefinementOptions {
  std::uint32_t max_rounds = 5;  // assignment rounds at most (it stops earlier when nothing moves)
  // Each match may go to the nearest this many candidates of its current vertex (by its own
  // row; ties: the earlier candidate), the others not at all; 0: any. The default takes every
  // candidate at N <= 100 (about 3 N of them), and keeps the costs' work O(N^2) beyond.
  std::size_t max_candidates_per_match = 400;
};

// `rows`: the current target rows in match order (row i from match i's target vertex, raw mesh
// units, as adaptive_sampling.h takes them), the input solver's own rows (Dijkstra's without
// one: an undone round computes them again); updated in place. Each round assigns every match i
// the candidate c minimising
//   sum_{l != i} w_il |D_s(i, l) - d_t(c, x_l) / diameter|
// (x_l: the current target vertices, w: the input's weights), as one minimum-cost bijection onto
// the candidates, then recomputes the rows of the moved matches. Stops after max_rounds, when
// nothing moves, or after a round that does not lower the weighted D_iso (that round undone, its
// rows computed again). Runs on the context's threads (results do not depend on them); no
// progress events. Cost per round: O(N^2 K + N M log K) costs (K = min(M, max_candidates_per_match)),
// the assignment (O(N^2 M) at worst, far less from a map near its optimum), one distance run
// per moved match (two in an undone round). Memory beside the rows: O(N M) costs.
// Fails with kInvalidArgument on sizes that do not fit, kCancelled/kDeadlineExceeded.
Result<CandidateRefinementStats> refine_on_candidates(const CandidateRefinementInput& input, GeodesicRows& rows,
                                                      const CandidateRefinementOptions& options,
                                                      const StageContext& context);

}  // namespace isocorr
