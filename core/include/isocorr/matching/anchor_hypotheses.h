// Initial bijections of a part onto its whole that do not rest on extremities. A part's
// extremities are partly its cut's (a rim is far from everything), and the whole's tips it
// does show may not be among its own extremities; the initial bijection chosen from them was
// wrong on most range views and cuts of issue 26, where the true map had the lower distortion.
// Anchors are instead a few samples deep inside the part whose distances to each other cannot
// have been cut short (distance_bounds.h: D <= M), so the whole has them exactly; every tuple
// of the whole's samples with those distances (within tau) is a hypothesis, ranked by how well
// every other sample of the part finds a place on the whole given the anchors.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "isocorr/ga/initial_bijection.h"
#include "isocorr/sampling/distance_bounds.h"
#include "isocorr/sampling/sample_set.h"

namespace isocorr {

// Anchors per hypothesis, and hypotheses handed on.
inline constexpr std::size_t kAnchors = 4;
inline constexpr std::size_t kAnchorHypotheses = 16;

// Indices of up to kAnchors samples of the part: the one farthest from the boundary, then
// farthest point sampling among the samples over one sample spacing from the boundary whose
// distances to every anchor chosen are exact. Fewer than 3: none (the part is too thin to
// anchor). O(N^2).
std::vector<std::uint32_t> anchor_samples(const SampleSet& part, const DistanceBounds& bounds);

// Up to `count` hypotheses, best first: the anchors matched to distinct samples of the whole
// whose distances agree with the anchors' within tau (normalised units, as the GA's
// compatibility test), ranked by the mean over the part's samples of the least residual
// (DistanceBounds::residual) of their distances to the anchors against those of some sample of
// the whole. Each candidate's d_iso is that rank's value. Empty when bounds are exact or no
// anchors. Deterministic, the same for any `threads` (0: one per core; the placements are
// spread over them). O(T k^2 + min(T, 1000) N M k) for T consistent tuples, capped at 200 000.
std::vector<BijectionCandidate> anchor_hypotheses(const SampleSet& part, const DistanceBounds& bounds,
                                                  const SampleSet& whole, double tau,
                                                  std::size_t count = kAnchorHypotheses, unsigned threads = 1);

}  // namespace isocorr
