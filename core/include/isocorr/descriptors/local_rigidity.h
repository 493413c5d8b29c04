// Local rigidity: what intrinsic distances cannot see. Bodies are piecewise rigid, so a right
// map carries each small patch of matches onto its images by nearly a rigid motion, whatever
// the pose; a map that lays a part over the wrong region (the back over the chest, a view over
// the wrong side) or scrambles it carries patches onto surface of another shape.
#pragma once

#include <cstddef>
#include <functional>
#include <span>

#include "isocorr/util/vec3.h"

namespace isocorr {

// Matches a patch holds besides its centre (a sample and its ring of nearest samples: enough
// points to fix a rotation robustly, few enough to stay on one limb at N = 100), and the share of
// the lowest patch residuals averaged (a right map's joints bend: they are the rest). First
// picked on the partial dev pairs; cross-validated by subject on the confidence's training runs
// only, where every k in {6, 10, 15} and share in {0.5, 0.75, 1} fits within 0.007 of Brier and
// these within 0.002 of the best (docs/algorithm.md, Confidence): kept, not tuned further.
inline constexpr std::size_t kRigidityNeighbours = 10;
inline constexpr double kRigidShare = 0.75;

// For each match i (source point i -> target point i): its patch is i and the
// kRigidityNeighbours matches nearest to it by `source_distance(i, j)` (the source's geodesic
// distance between the points of matches i and j; ties to the lower index); the rotation (no reflection) and
// translation that best carry the patch's source points onto its target points (Kabsch); its
// residual is the RMS distance left after that motion over the RMS distance of the patch's
// source points from their centroid (scale-free; 0 for a rigid motion, about 1.4 for unrelated
// points). Returns the mean of the lowest kRigidShare of the residuals, NaN when there are
// fewer than kRigidityNeighbours + 1 matches or the sizes disagree. O(N^2) distances looked
// up, O(N) memory.
double local_rigidity(std::span<const Vec3> source_points, std::span<const Vec3> target_points,
                      const std::function<float(std::size_t, std::size_t)>& source_distance);

}  // namespace isocorr
