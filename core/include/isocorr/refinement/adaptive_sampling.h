// Adaptive sampling (paper Sec. 5, Eq. 5): the matched target samples are moved over the
// target mesh, one at a time (coordinate descent), to where they fit the fixed source samples
// better, while a radius term keeps them evenly spaced.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "isocorr/geodesics/distance_solver.h"
#include "isocorr/mesh/edge_graph.h"
#include "isocorr/geodesics/geodesics.h"
#include "isocorr/util/progress.h"
#include "isocorr/sampling/sample_set.h"
#include "isocorr/util/stage_context.h"
#include "isocorr/util/status.h"

namespace isocorr {

struct AdaptiveSamplingOptions {
  // Weight of the even-spacing (radius) term of Eq. 5; >= 0 (the paper's 0.5 suits distances
  // at the diameter scale; at the area scale the term has less to correct).
  double alpha = 0.1;
  std::uint32_t max_sweeps = 30;   // sweeps over all samples at most
  // Candidate positions for a sample: 0 = its one-ring (paper); > 0 = every vertex within this
  // normalised geodesic radius (a multi-step move per sweep, see docs/algorithm.md).
  double search_radius = 0.05;
  // search_radius holds up to this many matches and shrinks with the sample spacing beyond,
  // by sqrt(radius_samples / N): denser samples move less, and a match's candidates stay about
  // as many as its neighbours' spacing allows (0: search_radius at any N).
  std::size_t radius_samples = 100;
  // A move must lower the energy (Eq. 5, normalised) by more than this; each move costs one
  // Dijkstra run, and late sweeps make many moves that gain almost nothing.
  double min_gain = 0.0;
};

// What one run moves: the fixed source samples and the target mesh the matches move over.
struct AdaptiveSamplingInput {
  const SampleSet& source;        // the source samples' normalised distances (N x N)
  const EdgeGraph& target_graph;  // where the matched target vertices move
  double target_diameter = 1;     // divides target distances (mesh units) to compare them; > 0
  GeodesicRows target_rows;       // the current target vertices' rows (raw), match order (row i: match i)
  const DistanceSolver* solver = nullptr;  // where a moved match's new row comes from; null: Dijkstra
  std::span<const float> weights = {};     // N x N locality weights (locality_weights.h); empty: uniform
};

// Where this run stands in a longer one (state, not options).
struct AdaptiveSamplingRun {
  // Sweeps made by earlier runs on the same map: progress events number this run's sweeps from
  // first_sweep + 1, so that a staged run reports one increasing count.
  std::uint32_t first_sweep = 0;
  std::uint32_t max_sweeps = 0;  // > 0: this many sweeps at most instead of the options' max_sweeps
};

struct AdaptiveSamplingResult {
  std::vector<std::uint32_t> target_vertices;  // new target vertex of each match
  GeodesicRows target_rows;                    // their rows (raw), in match order
  double energy_before = 0, energy_after = 0;  // Eq. 5, normalised (weighted D_iso term)
  double d_iso_before = 0, d_iso_after = 0;
  double weighted_d_iso_after = 0;             // the D_iso term of the energy at the end
  std::uint32_t sweeps = 0;
  std::uint32_t moves = 0;
};

// Energy (normalised form of Eq. 5): D_iso of the map + alpha |r_t - r_s|, where r is the mean
// distance from a sample to its nearest other sample. Moves of match i consider only the terms
// that involve i (the paper's local updates); a move is taken when it lowers the energy, and
// the moved sample's geodesic row is recomputed (one distance run of the input's solver).
// Cost per sweep: O(N (C N + N^2)) for C candidates, plus one distance run per move.
// The weights weigh the pairs of the D_iso term of the energy; d_iso_before/after are always
// the unweighted Eq. 1. The context's threads run the distance runs in parallel; results do not
// depend on them; each sweep is one progress event. Fails with kCancelled/kDeadlineExceeded,
// kInvalidArgument for rows or weights of the wrong size.
Result<AdaptiveSamplingResult> adaptive_sampling(AdaptiveSamplingInput input, const AdaptiveSamplingOptions& options,
                                                 const StageContext& context, AdaptiveSamplingRun run = {});

}  // namespace isocorr
