// Surface fit (surface_fit.h): a rigidly moved copy of the target's surface fits it exactly,
// wherever it lies; a map that lays a curved region on a flatter one does not; the result does
// not depend on the threads, and inputs it cannot judge give NaN.
#include "isocorr/descriptors/surface_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "isocorr/descriptors/orientation.h"
#include "isocorr/mesh/procedural_shapes.h"

namespace isocorr {
namespace {

// An ellipsoid with semi-axes 3, 1.5 and 1: its tips along x are far more curved than its
// flanks, so that a patch of a tip laid on a flank leaves a gap no rigid motion closes.
TriangleMesh ellipsoid() {
  TriangleMesh m = icosphere(4);
  for (Vec3& p : m.positions) p = {3 * p[0], 1.5 * p[1], p[2]};
  return m;
}

Vec3 turned(const Vec3& p, double t, const Vec3& shift) {
  return {std::cos(t) * p[0] - std::sin(t) * p[1] + shift[0], std::sin(t) * p[0] + std::cos(t) * p[1] + shift[1],
          p[2] + shift[2]};
}

struct Case {
  TriangleMesh source, target;
  std::vector<Vec3> normals;
  std::vector<std::uint32_t> from, to;
  double spacing = 0;
  SurfaceFitInput input() const {
    return {.source_positions = source.positions,
            .target_positions = target.positions,
            .target_normals = normals,
            .source_vertices = from,
            .target_vertices = to,
            .source_distance =
                [this](std::size_t i, std::size_t j) {
                  const Vec3 &a = source.positions[from[i]], &b = source.positions[from[j]];
                  return static_cast<float>(std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]));
                },
            .spacing = spacing};
  }
};

// The source is the ellipsoid, the target the same surface turned about z and shifted; 100
// matches spread over it (every 25th vertex), each sent to its own vertex's copy.
Case right_map() {
  Case c;
  c.source = ellipsoid();
  c.target = c.source;
  for (Vec3& p : c.target.positions) p = turned(p, 0.8, {5, -3, 2});
  c.normals = compute_vertex_normals(c.target).normals;
  for (std::uint32_t v = 0; v < c.source.n_vertices() && c.from.size() < 100; v += 25) {
    c.from.push_back(v);
    c.to.push_back(v);
  }
  // About the distance between neighbouring matches: sqrt(area / matches), the ellipsoid's area
  // being about 40.
  c.spacing = std::sqrt(40.0 / static_cast<double>(c.from.size()));
  return c;
}

TEST(SurfaceFit, ARigidlyMovedCopyFitsExactly) {
  const Case c = right_map();
  EXPECT_LT(surface_fit(c.input(), 1), 1e-6);
}

TEST(SurfaceFit, ATipLaidOnAFlankFitsWorseThanTheTruth) {
  Case c = right_map();
  const double right = surface_fit(c.input(), 1);
  // Each image moved a quarter turn about z on the unmoved ellipsoid: the tips' patches land on
  // the flanks (the vertex nearest the turned point), the flanks' on the tips.
  const TriangleMesh still = ellipsoid();
  for (std::size_t i = 0; i < c.from.size(); ++i) {
    const Vec3 want = turned(turned(still.positions[c.from[i]], M_PI / 2, {0, 0, 0}), 0.8, {5, -3, 2});
    double best = std::numeric_limits<double>::infinity();
    for (std::uint32_t v = 0; v < c.target.n_vertices(); ++v) {
      const Vec3& p = c.target.positions[v];
      const double d = std::hypot(p[0] - want[0], p[1] - want[1], p[2] - want[2]);
      if (d < best) {
        best = d;
        c.to[i] = v;
      }
    }
  }
  const double wrong = surface_fit(c.input(), 1);
  EXPECT_GT(wrong, 0.02);
  EXPECT_GT(wrong, 100 * right + 0.01);
}

TEST(SurfaceFit, TheThreadsDoNotChangeTheResult) {
  Case c = right_map();
  // A map off by one vertex everywhere, so that the residuals are not all zero.
  for (auto& t : c.to) t = (t + 1) % static_cast<std::uint32_t>(c.target.n_vertices());
  EXPECT_EQ(surface_fit(c.input(), 1), surface_fit(c.input(), 2));
  EXPECT_EQ(surface_fit(c.input(), 1), surface_fit(c.input(), 0));
}

TEST(SurfaceFit, WhatItCannotJudgeIsNaN) {
  Case c = right_map();
  Case few = c;
  few.from.resize(kSurfaceFitSeeds);
  few.to.resize(kSurfaceFitSeeds);
  EXPECT_TRUE(std::isnan(surface_fit(few.input(), 1)));
  Case flat = c;
  flat.spacing = 0;
  EXPECT_TRUE(std::isnan(surface_fit(flat.input(), 1)));
  Case outside = c;
  outside.to[3] = static_cast<std::uint32_t>(c.target.n_vertices());
  EXPECT_TRUE(std::isnan(surface_fit(outside.input(), 1)));
  Case unequal = c;
  unequal.to.pop_back();
  EXPECT_TRUE(std::isnan(surface_fit(unequal.input(), 1)));
}

}  // namespace
}  // namespace isocorr
