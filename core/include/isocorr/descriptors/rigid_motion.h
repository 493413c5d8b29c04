// The rigid motion (a rotation, never a reflection, and a translation) that best carries one
// point set onto another, in the least-squares sense (Kabsch's method).
#pragma once

#include <cstddef>

#include <Eigen/Dense>

namespace isocorr {

struct RigidMotion {
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Vector3d operator()(const Eigen::Vector3d& p) const { return r * p + t; }
};

// The motion minimising sum_i |r p[i] + t - q[i]|^2 over rotations r (det +1) and translations
// t, for n >= 1 point pairs (p[i] -> q[i]); degenerate sets (fewer than three points not on one
// line) get one of the minimisers. O(n).
RigidMotion best_rigid_motion(const Eigen::Vector3d* p, const Eigen::Vector3d* q, std::size_t n);

}  // namespace isocorr
