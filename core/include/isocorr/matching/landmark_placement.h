// Landmarks checked against the map they are read from. A landmark is an extremity sample of
// the source with its image in the map the initial bijection leads to. Where the two shapes'
// extremities do not correspond one to one (a tail tip the target's sampling passed by, a hand
// the injection sent to the other hand), a landmark's image can be wrong while the map around
// it is right; its distances to its neighbours' images then say where it belongs.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "isocorr/sampling/sample_set.h"

namespace isocorr {

// Source samples a landmark is placed by: its nearest samples that are no landmark (a ring
// around it, as local_rigidity's patch; near, so that the distances compared change little
// with the pose). Fewer than four (a tiny sampling) fix no point up to its symmetries
// (anchor_hypotheses.h): nothing is placed.
inline constexpr std::size_t kPlacementAnchors = 10;
inline constexpr std::size_t kMinPlacementAnchors = 4;
// An image is replaced only when it fits its anchors' images at least this many times worse
// than the best-fitting target sample does: a right landmark's own image fits within a few
// tens of percent of the best (the sampling's precision), a landmark sent to the wrong limb
// several times worse (docs/algorithm.md, Landmarks).
inline constexpr double kInconsistentFactor = 2.0;

// For each landmark k (source sample landmarks[k], image map[landmarks[k]]): the cost of a
// target sample t is the sum over the landmark's anchors l of |D_s(landmark, l) -
// D_t(t, map[l])| (normalised distances; the source's and target's scales matched). The image
// becomes the cheapest t when map's image costs more than kInconsistentFactor times as much,
// lies more than one target sample spacing (SampleSet::median_spacing) from t, and t is no
// other landmark's image; else it stays map's. Returns the K images in the landmarks' order;
// empty when `map` does not hold one target sample per source sample.
// O(K (N log N + kPlacementAnchors M) + M^2).
std::vector<std::uint32_t> place_landmarks(const SampleSet& source, const SampleSet& target,
                                           std::span<const std::uint32_t> landmarks,
                                           std::span<const std::uint32_t> map);

}  // namespace isocorr
