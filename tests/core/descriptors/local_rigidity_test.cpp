// Local rigidity (local_rigidity.h): a rigid motion leaves nothing, a mirror or a scrambled map
// leaves patches that no rotation fits, and a body bent at a joint stays near rigid.
#include "isocorr/descriptors/local_rigidity.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace isocorr {
namespace {

// Points on a cylinder of radius 1 along x (a limb), and their Euclidean distances (on a
// cylinder's short patches close enough to its geodesics for choosing neighbours).
std::vector<Vec3> limb(std::size_t n, std::mt19937& rng) {
  std::uniform_real_distribution<double> along(0.0, 6.0), angle(0.0, 2 * M_PI);
  std::vector<Vec3> p(n);
  for (auto& x : p) {
    const double a = angle(rng);
    x = {along(rng), std::cos(a), std::sin(a)};
  }
  return p;
}
std::function<float(std::size_t, std::size_t)> distances(const std::vector<Vec3>& p) {
  return [p](std::size_t i, std::size_t j) {
    return static_cast<float>(std::hypot(p[i][0] - p[j][0], p[i][1] - p[j][1], p[i][2] - p[j][2]));
  };
}
// Rotation about z by t, then a shift.
Vec3 moved(const Vec3& x, double t, const Vec3& shift) {
  return {std::cos(t) * x[0] - std::sin(t) * x[1] + shift[0], std::sin(t) * x[0] + std::cos(t) * x[1] + shift[1],
          x[2] + shift[2]};
}

TEST(LocalRigidity, ARigidMotionLeavesNothing) {
  std::mt19937 rng(1);
  const auto p = limb(200, rng);
  std::vector<Vec3> q;
  for (const Vec3& x : p) q.push_back(moved(x, 0.7, {3, -2, 5}));
  EXPECT_LT(local_rigidity(p, q, distances(p)), 1e-6);
}

TEST(LocalRigidity, AMirrorAndAScrambledMapAreFarFromRigid) {
  std::mt19937 rng(2);
  const auto p = limb(200, rng);
  std::vector<Vec3> mirror, scrambled = p;
  for (const Vec3& x : p) mirror.push_back({x[0], x[1], -x[2]});
  std::shuffle(scrambled.begin(), scrambled.end(), rng);
  const auto d = distances(p);
  // No rotation undoes the reflection of a curved patch (a flat one's mirror is a turn: the
  // orientation check, orientation.h, is what tells mirrors apart).
  EXPECT_GT(local_rigidity(p, mirror, d), 0.1);
  EXPECT_GT(local_rigidity(p, scrambled, d), 0.8);
}

TEST(LocalRigidity, ALimbBentAtAJointStaysNearRigid) {
  // Each half moves rigidly; only patches across the joint (x near 3) bend, and they are the
  // fewest: the lowest 75% of the residuals leave them out.
  std::mt19937 rng(3);
  const auto p = limb(400, rng);
  std::vector<Vec3> q;
  for (const Vec3& x : p) q.push_back(x[0] < 3 ? x : moved({x[0] - 3, x[1], x[2]}, 1.2, {3, 0, 0}));
  const double bent = local_rigidity(p, q, distances(p));
  EXPECT_LT(bent, 0.05);
  std::vector<Vec3> scrambled = q;
  std::shuffle(scrambled.begin(), scrambled.end(), rng);
  EXPECT_GT(local_rigidity(p, scrambled, distances(p)), 10 * bent);
}

TEST(LocalRigidity, TooFewMatchesOrSizesThatDisagreeAreUnknown) {
  std::mt19937 rng(4);
  const auto p = limb(kRigidityNeighbours, rng);  // one short of a patch
  EXPECT_TRUE(std::isnan(local_rigidity(p, p, distances(p))));
  const auto more = limb(50, rng);
  std::vector<Vec3> fewer(more.begin(), more.end() - 1);
  EXPECT_TRUE(std::isnan(local_rigidity(more, fewer, distances(more))));
}

}  // namespace
}  // namespace isocorr
