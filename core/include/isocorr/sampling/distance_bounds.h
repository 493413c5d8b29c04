// What a part's sample distances say of its whole's. On a part of a surface the geodesic
// between two samples can only be longer than on the whole: paths through the missing region
// are gone. A path of the whole through the missing region leaves the part at a boundary point
// p and comes back at a boundary point q, so it is at least d(i, p) + |p - q| + d(q, j) long
// (|p - q| the straight line: no surface path between them is shorter). So for samples i, j of
// the part with distance D_ij, the whole's distance between their images lies in
//   [min(D_ij, M_ij), D_ij],   M_ij = min over boundary points p, q of d(i, p) + |p - q| + d(q, j)
// — a point for pairs whose path cannot have been cut short, an interval for the others.
// A complete shape has no boundary: every interval is the point D_ij (exact()).
#pragma once

#include <algorithm>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "isocorr/geodesics/geodesics.h"
#include "isocorr/mesh/mesh.h"

namespace isocorr {

class DistanceBounds {
 public:
  DistanceBounds() = default;  // a complete shape: every distance exact

  // The bounds of the N samples whose full rows (raw, mesh units, sample order) are `rows`,
  // on a mesh with these boundary vertices; divided by `diameter` as the sample set's
  // distances are. Boundaries of more than kMaxBoundaryPoints vertices are thinned evenly (M
  // then errs by at most the gap between kept points). Empty boundary: exact.
  // O(N B^2 + N^2 B) for B kept boundary points; N^2 floats.
  static DistanceBounds of_part(const TriangleMesh& mesh, const GeodesicRows& rows,
                                std::span<const std::uint32_t> boundary, double diameter);
  static constexpr std::size_t kMaxBoundaryPoints = 512;

  bool exact() const { return lower_.empty(); }
  // Each sample's distance to the part's boundary (same units); empty when exact.
  const std::vector<float>& margins() const { return margins_; }

  // The least distance the whole may have between the images of samples i and j, given the
  // part's distance d between them. O(1).
  double lower(double d, std::uint32_t i, std::uint32_t j) const {
    if (exact()) return d;
    const double m = lower_[i * n_ + j];
    return m < d ? m : d;
  }
  // How far the whole's distance t between the images lies outside [lower, d]: |d - t| when
  // exact; t - d when the whole's is longer (never right); lower - t when it is shorter than any
  // path through the missing region could make it; 0 inside. O(1).
  double residual(double d, std::uint32_t i, std::uint32_t j, double t) const { return outside(t, lower(d, i, j), d); }
  // How far t lies outside [lo, hi] (lo <= hi): t - hi above, lo - t below, 0 inside; residual's
  // formula, for loops that hold an interval's ends already (part_replacement.h). O(1).
  template <class T>
  static T outside(T t, T lo, T hi) {
    return std::max(t - hi, T(0)) + std::max(lo - t, T(0));
  }

 private:
  std::size_t n_ = 0;
  std::vector<float> lower_;  // M_ij / diameter, N x N
  std::vector<float> margins_;
};

}  // namespace isocorr
