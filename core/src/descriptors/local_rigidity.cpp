#include "isocorr/descriptors/local_rigidity.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

namespace isocorr {

double local_rigidity(std::span<const Vec3> source_points, std::span<const Vec3> target_points,
                      const std::function<float(std::size_t, std::size_t)>& source_distance) {
  const std::size_t n = source_points.size();
  constexpr std::size_t k = kRigidityNeighbours;
  if (n < k + 1 || target_points.size() != n) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  std::vector<std::size_t> order(n), patch;
  std::vector<float> row(n);
  std::vector<double> residuals;
  residuals.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) row[j] = source_distance(i, j);
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::swap(order[i], order.back());  // i itself is the patch's centre, not a neighbour
    std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(k), order.end() - 1,
                      [&](std::size_t a, std::size_t b) { return row[a] < row[b] || (row[a] == row[b] && a < b); });
    patch.assign(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(k));
    patch.push_back(i);
    Eigen::Vector3d ps = Eigen::Vector3d::Zero(), qs = Eigen::Vector3d::Zero();
    for (std::size_t j : patch) {
      ps += Eigen::Vector3d(source_points[j][0], source_points[j][1], source_points[j][2]);
      qs += Eigen::Vector3d(target_points[j][0], target_points[j][1], target_points[j][2]);
    }
    const double m = static_cast<double>(patch.size());
    ps /= m;
    qs /= m;
    Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
    double pp = 0, qq = 0;
    for (std::size_t j : patch) {
      const Eigen::Vector3d p = Eigen::Vector3d(source_points[j][0], source_points[j][1], source_points[j][2]) - ps;
      const Eigen::Vector3d q = Eigen::Vector3d(target_points[j][0], target_points[j][1], target_points[j][2]) - qs;
      h += p * q.transpose();
      pp += p.squaredNorm();
      qq += q.squaredNorm();
    }
    if (!(pp > 0)) continue;  // the patch's source points coincide: no shape to compare
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const double d = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
    const Eigen::Vector3d s = svd.singularValues();
    // |q - R p|^2 summed = pp + qq - 2 trace(R H), trace(R H) = s0 + s1 + d s2 for the best R.
    const double left = std::max(0.0, pp + qq - 2 * (s[0] + s[1] + d * s[2]));
    residuals.push_back(std::sqrt(left / pp));
  }
  if (residuals.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(residuals.begin(), residuals.end());
  const auto kept = std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(kRigidShare * static_cast<double>(residuals.size()))));
  return std::accumulate(residuals.begin(), residuals.begin() + static_cast<std::ptrdiff_t>(kept), 0.0) /
         static_cast<double>(kept);
}

}  // namespace isocorr
