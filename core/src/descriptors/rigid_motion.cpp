#include "isocorr/descriptors/rigid_motion.h"

namespace isocorr {

RigidMotion best_rigid_motion(const Eigen::Vector3d* p, const Eigen::Vector3d* q, std::size_t n) {
  Eigen::Vector3d pc = Eigen::Vector3d::Zero(), qc = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    pc += p[i];
    qc += q[i];
  }
  pc /= static_cast<double>(n);
  qc /= static_cast<double>(n);
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < n; ++i) h += (p[i] - pc) * (q[i] - qc).transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
  RigidMotion m;
  m.r = svd.matrixV() * d * svd.matrixU().transpose();
  m.t = qc - m.r * pc;
  return m;
}

}  // namespace isocorr
