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
#include "isocorr/util/status.h"

namespace isocorr {

struct CandidateRefinementStats {
  std::uint32_t rounds = 0;  // assignment rounds solved
  std::uint32_t moves = 0;   // matches moved, summed over the rounds
};

// `rows`: the current target rows in match order (row i from match i's target vertex, raw mesh
// units, as adaptive_sampling.h takes them); updated in place. `candidates`: distinct target
// vertex ids; those unreachable from the matches are ignored, the matches' own vertices are
// always candidates. Each round assigns every match i the candidate c minimising
//   sum_{l != i} w_il |D_s(i, l) - d_t(c, x_l) / diameter|
// (x_l: the current target vertices, w: locality_weights.h, empty = uniform), as one minimum-cost
// bijection onto the candidates, then recomputes the rows of the moved matches (`solver`, or
// Dijkstra when null). Stops after `max_rounds` or when nothing moves.
// Cost per round: O(N^2 M) costs and assignment, one distance run per moved match.
// Fails with kInvalidArgument on sizes that do not fit, kCancelled/kDeadlineExceeded.
Result<CandidateRefinementStats> refine_on_candidates(const SampleSet& source, const EdgeGraph& target_graph,
                                                      double target_diameter, GeodesicRows& rows,
                                                      std::span<const std::uint32_t> candidates,
                                                      std::span<const float> weights, std::uint32_t max_rounds,
                                                      const DistanceSolver* solver, unsigned threads,
                                                      const CancelToken* cancel);

}  // namespace isocorr
