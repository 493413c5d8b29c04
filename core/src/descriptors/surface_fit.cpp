#include "isocorr/descriptors/surface_fit.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

#include "isocorr/descriptors/rigid_motion.h"
#include "isocorr/util/parallel.h"
#include "isocorr/util/point_tree.h"

namespace isocorr {
namespace {

Eigen::Vector3d ev(const Vec3& v) { return {v[0], v[1], v[2]}; }

// nanoflann's result set for the nearest point, started from a known point and its squared
// distance (or from none, at infinity): the tree then visits only cells nearer than that point,
// and a point at the same distance does not replace it.
struct NearestFrom {
  using DistanceType = double;
  using IndexType = std::uint32_t;
  double squared_distance;
  std::uint32_t id;
  std::size_t size() const { return 1; }
  bool full() const { return true; }
  bool addPoint(double d, std::uint32_t i) {
    if (d < squared_distance) {
      squared_distance = d;
      id = i;
    }
    return true;
  }
  double worstDist() const { return squared_distance; }
};

// The point-to-plane RMS residual of one patch after iterative closest point from `motion`.
double patch_residual(const std::vector<Eigen::Vector3d>& patch, RigidMotion motion, const PointTree& tree,
                      const SurfaceFitInput& in) {
  const std::size_t p = patch.size();
  std::vector<Eigen::Vector3d> nearest(p);
  std::vector<std::uint32_t> ids(p);
  // From the second round on, each vertex's search starts from its nearest vertex of the round
  // before (a small motion apart): the same nearest vertices for less of the tree visited
  // (docs/algorithm.md, Speed).
  bool paired = false;
  const auto pair_up = [&] {
    for (std::size_t k = 0; k < p; ++k) {
      const Eigen::Vector3d moved = motion(patch[k]);
      const double query[3] = {moved[0], moved[1], moved[2]};
      NearestFrom nearest_from{std::numeric_limits<double>::infinity(), 0};
      if (paired) {
        const Vec3& q = in.target_positions[ids[k]];
        const double dx = q[0] - query[0], dy = q[1] - query[1], dz = q[2] - query[2];
        nearest_from = {dx * dx + dy * dy + dz * dz, ids[k]};
      }
      tree.findNeighbors(nearest_from, query, nanoflann::SearchParams());
      ids[k] = nearest_from.id;
      nearest[k] = ev(in.target_positions[ids[k]]);
    }
    paired = true;
  };
  for (int it = 0; it < kSurfaceFitIterations; ++it) {
    pair_up();
    motion = best_rigid_motion(patch.data(), nearest.data(), p);
  }
  pair_up();
  double sum = 0;
  for (std::size_t k = 0; k < p; ++k) {
    const double off = (motion(patch[k]) - nearest[k]).dot(ev(in.target_normals[ids[k]]));
    sum += off * off;
  }
  return std::sqrt(sum / static_cast<double>(p));
}

}  // namespace

double surface_fit(const SurfaceFitInput& in, unsigned threads) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::size_t n = in.source_vertices.size();
  if (n < kSurfaceFitSeeds + 1 || in.target_vertices.size() != n || !(in.spacing > 0) ||
      in.target_normals.size() != in.target_positions.size() || !in.source_distance) {
    return nan;
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (in.source_vertices[i] >= in.source_positions.size() || in.target_vertices[i] >= in.target_positions.size()) {
      return nan;
    }
  }
  const PointCloud target_cloud{in.target_positions};
  const PointTree target_tree(3, target_cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  const PointCloud source_cloud{in.source_positions};
  const PointTree source_tree(3, source_cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  const std::size_t fitted = std::min(n, kSurfaceFitMaxMatches);
  const double radius = kSurfaceFitRadius * in.spacing;
  std::vector<double> residuals(fitted, nan);
  parallel_for(fitted, threads, [&](std::size_t begin, std::size_t end) {
    std::vector<std::size_t> order(n);
    std::vector<std::pair<std::uint32_t, double>> ball;
    for (std::size_t i = begin; i < end; ++i) {
      // The match and its nearest matches fix the initial motion.
      std::iota(order.begin(), order.end(), std::size_t{0});
      std::swap(order[i], order[0]);
      std::partial_sort(order.begin() + 1, order.begin() + 1 + static_cast<std::ptrdiff_t>(kSurfaceFitSeeds),
                        order.end(), [&](std::size_t a, std::size_t b) {
                          const float da = in.source_distance(i, a), db = in.source_distance(i, b);
                          return da < db || (da == db && a < b);
                        });
      std::vector<Eigen::Vector3d> from(kSurfaceFitSeeds + 1), to(kSurfaceFitSeeds + 1);
      for (std::size_t k = 0; k <= kSurfaceFitSeeds; ++k) {
        from[k] = ev(in.source_positions[in.source_vertices[order[k]]]);
        to[k] = ev(in.target_positions[in.target_vertices[order[k]]]);
      }
      const RigidMotion start = best_rigid_motion(from.data(), to.data(), from.size());
      // The patch: source vertices near the match, every k-th by index when there are many.
      const Vec3& c = in.source_positions[in.source_vertices[i]];
      const double centre[3] = {c[0], c[1], c[2]};
      ball.clear();
      source_tree.radiusSearch(centre, radius * radius, ball, nanoflann::SearchParams(32, 0.0f, false));
      std::vector<std::uint32_t> ids(ball.size());
      for (std::size_t k = 0; k < ball.size(); ++k) ids[k] = ball[k].first;
      std::sort(ids.begin(), ids.end());
      const std::size_t stride = (ids.size() + kSurfaceFitPoints - 1) / kSurfaceFitPoints;
      std::vector<Eigen::Vector3d> patch;
      for (std::size_t k = 0; k < ids.size(); k += std::max<std::size_t>(stride, 1)) {
        patch.push_back(ev(in.source_positions[ids[k]]));
      }
      if (patch.size() < 3) continue;
      residuals[i] = patch_residual(patch, start, target_tree, in) / in.spacing;
    }
  });
  std::vector<double> known;
  for (double r : residuals) {
    if (!std::isnan(r)) known.push_back(r);
  }
  if (known.empty()) return nan;
  const std::size_t mid = known.size() / 2;
  std::nth_element(known.begin(), known.begin() + static_cast<std::ptrdiff_t>(mid), known.end());
  if (known.size() % 2 == 1) return known[mid];
  const double upper = known[mid];
  return 0.5 * (upper + *std::max_element(known.begin(), known.begin() + static_cast<std::ptrdiff_t>(mid)));
}

}  // namespace isocorr
