// A part's matches placed again by its distance bounds. A nearly right map of a range view is
// wrong mostly on the silhouette (docs/algorithm.md, Partial shapes): a sample there has part
// distances stretched by the missing side, and a place across the body (the other flank) fits
// those stretched distances as well as the true one fits the exact ones, so the objective,
// which compares |D_s - D_t|, keeps it. The part's distance bounds (distance_bounds.h) say that
// a whole's distance may be shorter than the part's where the path could have crossed the
// missing region, and never longer: measured by them, the true place fits and the one across
// the body does not.
#pragma once

#include <cstddef>
#include <cstdint>

#include "isocorr/geodesics/distance_solver.h"
#include "isocorr/geodesics/geodesics.h"
#include "isocorr/mesh/edge_graph.h"
#include "isocorr/sampling/distance_bounds.h"
#include "isocorr/sampling/sample_set.h"

namespace isocorr {

// Rounds over all matches at most: a bound on the work for inputs unlike the dev parts, whose
// rounds end by themselves after 1 to 6 (docs/algorithm.md, Partial shapes).
inline constexpr std::size_t kMaxReplacementRounds = 8;

struct PartReplacement {
  std::size_t moves = 0;   // matches moved, counted once per move
  std::size_t rounds = 0;  // rounds run (the last moved nothing, or kMaxReplacementRounds)
};

// `part`: the part's N samples (distances divided by `diameter`, as `bounds`' are); `rows`: row
// i is the whole's distances (mesh units) from match i's image rows.source(i), i in sample order.
// In rounds, for each match i in order: the cost of a whole vertex v is the sum over the other
// matches j of bounds.residual(D_ij, i, j, row_j[v] / diameter); the image moves to the
// cheapest v when its own cost is more than kInconsistentFactor (landmark_placement.h) times
// v's, v lies more than one sample spacing of the part (SampleSet::median_spacing) from it (a
// nearer place is adaptive sampling's to find) and v is no other match's image; row i is then
// recomputed (`solver` on `graph`, the whole's). Rounds end when one moves nothing. A complete
// shape's bounds (exact()) or fewer than kMinPlacementAnchors + 1 rows: nothing moves.
// Deterministic, the same on any `threads`.
// O(rounds N^2 V) plus one row per move.
PartReplacement replace_by_bounds(const SampleSet& part, const DistanceBounds& bounds, double diameter,
                                  const EdgeGraph& graph, const DistanceSolver& solver, GeodesicRows& rows,
                                  unsigned threads);

}  // namespace isocorr
