// Initial bijections of a part from rigid alignments. Bodies are piecewise rigid: whatever the
// pose, the part's largest rigid piece (a torso, a flank, a thigh) lies on the whole after some
// rotation and translation, and a rotation cannot mirror. A view's distances (its paths run
// along the silhouette) fit many wrong placements about as well as the truth (docs/algorithm.md,
// Partial shapes); how much of the part lands on the whole's surface, facing the same way, is
// extrinsic and tells many of them apart.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "isocorr/ga/initial_bijection.h"
#include "isocorr/mesh/mesh.h"
#include "isocorr/sampling/sample_set.h"
#include "isocorr/util/vec3.h"

namespace isocorr {

// Hypotheses handed on (as many as phi's anchored hypotheses, kAnchorHypotheses), and the seed
// stream of their triples. The search's inlier count orders the placements of a cap-like part
// (a view from above) poorly and each hypothesis is judged by its GA map's surface fit, so many
// are looked at (docs/algorithm.md, Partial shapes, has what the count gained and cost).
inline constexpr std::size_t kRigidHypotheses = 16;
inline constexpr std::uint64_t kRigidHypothesesStream = 0x5249474944;
// A twin's run takes the GA from every hypothesis and completes this many of them (phi's
// choice among them and the one whose GA map fits the whole's surface best), keeping the
// completed map that fits best (Matcher::run_rigid_hypotheses): the fewest that hold the
// choice the twin made before and the surface's own.
inline constexpr std::size_t kRigidCompletions = 2;

struct RigidHypothesesInput {
  const SampleSet& part;                 // its samples' geodesic distances (anchors spread by them)
  std::span<const Vec3> part_points;     // position of each part sample
  std::span<const Vec3> part_normals;    // unit outward normal of each part sample
  std::span<const Vec3> whole_points;    // position of each of the whole's samples
  std::span<const Vec3> whole_vertices;  // the whole's surface: every vertex ...
  std::span<const Vec3> whole_normals;   // ... and its unit outward normal
};

// The search's motions, best first, with the whole's surface they were scored against: what
// choosing hypotheses needs besides the whole's samples. They depend on the part's samples, the
// whole's surface and the seed, not on the whole's samples, so one search serves every sampling
// of the same whole (a part's two runs of its rigid twin). Empty when the input cannot be
// searched.
class RigidMotions {
 public:
  RigidMotions();
  ~RigidMotions();
  RigidMotions(RigidMotions&&) noexcept;
  RigidMotions& operator=(RigidMotions&&) noexcept;
  bool empty() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  friend RigidMotions search_rigid_motions(const RigidHypothesesInput&, std::uint64_t, unsigned);
  friend std::vector<BijectionCandidate> rigid_hypotheses(const RigidHypothesesInput&, const RigidMotions&,
                                                          std::size_t);
};

// Part triples (seeded, spread apart) matched to triples of points of the whole with the same
// Euclidean distances; each triple's rigid motion scored by how many part samples land near the
// whole's surface facing its way. `input.whole_points` is not read. O(kTriples A^3) motions at
// most (A alignment points), each screened on a few samples; on `threads` threads, the same
// result on any number.
RigidMotions search_rigid_motions(const RigidHypothesesInput& input, std::uint64_t seed, unsigned threads);

// Up to `count` hypotheses from a search over this input's part samples and whole surface (the
// same vertices in the same order: an input of other sizes gets none), best first: the best
// distinct motions give kAnchors anchor pairs each (inlying part samples spread by farthest
// point sampling, each with the whole sample nearest to where it lands). O(N W) for each motion
// looked at (W whole samples), in order until `count` are kept.
std::vector<BijectionCandidate> rigid_hypotheses(const RigidHypothesesInput& input, const RigidMotions& motions,
                                                 std::size_t count);

// Both in one call.
std::vector<BijectionCandidate> rigid_hypotheses(const RigidHypothesesInput& input, std::uint64_t seed,
                                                 std::size_t count, unsigned threads);

}  // namespace isocorr
