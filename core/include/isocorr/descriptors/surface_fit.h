// Surface fit: how closely the source's surface around each match lies on the target's surface
// once that patch is moved rigidly to where the map puts it. Local rigidity (local_rigidity.h)
// compares matched samples only, which carry the sampling's error of up to half a spacing; the
// surface does not. So a map that lays a region on the wrong side of a body (the chest on the
// back: a body turned front to back, which keeps a nearly symmetric shape's distances and every
// triple's orientation) fits the surface measurably worse than the truth does, although both
// are rigid motions at the samples' scale.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>

#include "isocorr/util/vec3.h"

namespace isocorr {

// A patch: the source vertices within this many sample spacings of the match's vertex (straight
// line), so that it holds the match's ring of neighbours and stays on one limb at N = 100 (as
// local rigidity's patch does).
inline constexpr double kSurfaceFitRadius = 1.5;
// The initial motion is fitted on the match and this many of its nearest matches: the fewest
// that fix a rotation robustly (three would, when exact).
inline constexpr std::size_t kSurfaceFitSeeds = 6;
// At most this many of a patch's vertices take part (every k-th in index order), which bounds
// the work on dense scans (a patch of the 200K scan holds thousands). Not swept (docs/algorithm.md).
inline constexpr std::size_t kSurfaceFitPoints = 400;
// Rounds of iterative closest point per patch (not swept either).
inline constexpr int kSurfaceFitIterations = 15;
// Only the first this many matches are fitted (farthest point samples are nested: the first
// ones spread evenly over the shape), so that the cost stops growing with N.
inline constexpr std::size_t kSurfaceFitMaxMatches = 100;

struct SurfaceFitInput {
  std::span<const Vec3> source_positions;  // every vertex of the source mesh
  std::span<const Vec3> target_positions;  // every vertex of the target mesh
  std::span<const Vec3> target_normals;    // a unit normal per target vertex
  std::span<const std::uint32_t> source_vertices;  // match i: its source vertex
  std::span<const std::uint32_t> target_vertices;  // match i: its image on the target
  // The source's geodesic distance between the vertices of matches i and j (which matches are
  // a match's nearest).
  std::function<float(std::size_t, std::size_t)> source_distance;
  double spacing = 0;  // the source's sample spacing, mesh units (> 0)
};

// For each of the first min(N, kSurfaceFitMaxMatches) matches: the source vertices within
// kSurfaceFitRadius spacings of its vertex (at most kSurfaceFitPoints of them), moved by the
// rigid motion that best carries the match and its kSurfaceFitSeeds nearest matches (by
// source_distance, ties to the lower index) onto their images, then kSurfaceFitIterations rounds
// of iterative closest point (each patch vertex paired with its nearest target vertex, the
// motion fitted again); the patch's residual is the RMS distance of the moved vertices from the
// target's tangent planes at their nearest vertices, in spacings. Returns the median residual
// (0 for a source patch that is a rigidly moved copy of the target's surface); NaN when there
// are fewer than kSurfaceFitSeeds + 1 matches, the spans disagree, a vertex id is out of range
// or spacing is not positive. O(V_t log V_t) for the target's k-d tree plus O(K P I log V_t)
// for K matches, P points, I iterations; the patches are spread over `threads` (0: one per
// hardware thread) and the result does not depend on their number.
double surface_fit(const SurfaceFitInput& input, unsigned threads);

}  // namespace isocorr
