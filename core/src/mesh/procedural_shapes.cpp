#include "isocorr/mesh/procedural_shapes.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "isocorr/util/random.h"
#include "isocorr/util/vec3.h"

namespace isocorr {
namespace {

// Rodrigues' rotation of v about the unit axis k by angle theta.
Vec3 rotate(const Vec3& v, const Vec3& k, double theta) {
  const double c = std::cos(theta), s = std::sin(theta);
  const Vec3 kv = cross(k, v);
  const double kd = dot(k, v) * (1 - c);
  return {v[0] * c + kv[0] * s + k[0] * kd, v[1] * c + kv[1] * s + k[1] * kd,
          v[2] * c + kv[2] * s + k[2] * kd};
}

double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}

}  // namespace

TriangleMesh icosphere(unsigned subdivisions) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  TriangleMesh m;
  m.positions = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                 {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : m.positions) p = normalize(p);
  m.triangles = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                 {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
                 {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
  for (unsigned level = 0; level < subdivisions; ++level) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> midpoint;
    auto mid = [&](std::uint32_t a, std::uint32_t b) {
      const auto key = std::minmax(a, b);
      auto it = midpoint.find(key);
      if (it != midpoint.end()) return it->second;
      const Vec3& p = m.positions[a];
      const Vec3& q = m.positions[b];
      m.positions.push_back(normalize({p[0] + q[0], p[1] + q[1], p[2] + q[2]}));
      const auto id = static_cast<std::uint32_t>(m.positions.size() - 1);
      midpoint.emplace(key, id);
      return id;
    };
    std::vector<Triangle> next;
    next.reserve(m.triangles.size() * 4);
    for (const Triangle& f : m.triangles) {
      const std::uint32_t a = mid(f[0], f[1]), b = mid(f[1], f[2]), c = mid(f[2], f[0]);
      next.push_back({f[0], a, c});
      next.push_back({f[1], b, a});
      next.push_back({f[2], c, b});
      next.push_back({a, b, c});
    }
    m.triangles = std::move(next);
  }
  return m;
}

TriangleMesh torus(double major_radius, double minor_radius, unsigned nu, unsigned nv) {
  TriangleMesh m;
  const double two_pi = 2.0 * std::acos(-1.0);
  for (unsigned i = 0; i < nu; ++i) {
    for (unsigned j = 0; j < nv; ++j) {
      const double u = two_pi * i / nu, v = two_pi * j / nv;
      m.positions.push_back({(major_radius + minor_radius * std::cos(v)) * std::cos(u),
                             (major_radius + minor_radius * std::cos(v)) * std::sin(u),
                             minor_radius * std::sin(v)});
    }
  }
  auto id = [&](unsigned i, unsigned j) { return static_cast<std::uint32_t>((i % nu) * nv + (j % nv)); };
  for (unsigned i = 0; i < nu; ++i) {
    for (unsigned j = 0; j < nv; ++j) {
      m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  return m;
}

TriangleMesh make_creature(const CreatureOptions& options) {
  struct Limb {
    Vec3 axis;
    double length;
    double width;  // angular half-width (radians) of the limb's base on the body
  };
  const Limb limbs[] = {
      {normalize({0.0, 0.1, 1.0}), 0.7, 0.32},    // head
      {normalize({1.0, 0.0, 0.25}), 1.5, 0.22},   // arm, long
      {normalize({-1.0, 0.1, 0.35}), 1.1, 0.22},  // arm, short
      {normalize({0.45, 0.0, -1.0}), 1.8, 0.26},  // leg, long
      {normalize({-0.5, 0.1, -1.0}), 1.45, 0.26}, // leg, short
      {normalize({0.0, -1.0, -0.2}), 0.9, 0.18},  // tail
  };
  TriangleMesh m = icosphere(options.subdivisions);
  for (Vec3& p : m.positions) {
    const Vec3 u = p;  // unit direction on the base sphere
    double radius = 1.0;
    std::size_t dominant = 0;
    double dominant_weight = -1;
    for (std::size_t k = 0; k < std::size(limbs); ++k) {
      const double angle = std::acos(std::clamp(dot(u, limbs[k].axis), -1.0, 1.0));
      const double w = std::exp(-(angle * angle) / (limbs[k].width * limbs[k].width));
      radius += limbs[k].length * w;
      if (w > dominant_weight) {
        dominant_weight = w;
        dominant = k;
      }
    }
    p = {u[0] * radius, u[1] * radius, u[2] * radius};
    // Articulation: beyond the joint the limb turns rigidly about an axis through the joint;
    // a short ramp blends the turn in, so the surface stays connected and nearly isometric.
    const Limb& limb = limbs[dominant];
    const double joint = 1.0 + 0.35 * limb.length;
    const double along = dot(p, limb.axis);
    if (options.pose != 0.0 && along > joint) {
      Vec3 hinge = cross(limb.axis, {0.0, 1.0, 0.0});
      if (dot(hinge, hinge) < 1e-6) hinge = cross(limb.axis, {1.0, 0.0, 0.0});
      hinge = normalize(hinge);
      const double theta = options.pose * 0.9 * smoothstep((along - joint) / 0.6);
      const Vec3 centre = {limb.axis[0] * joint, limb.axis[1] * joint, limb.axis[2] * joint};
      const Vec3 rel = {p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]};
      const Vec3 r = rotate(rel, hinge, theta);
      p = {centre[0] + r[0], centre[1] + r[1], centre[2] + r[2]};
    }
  }
  return m;
}

PermutedMesh permute_vertices(const TriangleMesh& mesh, std::uint64_t seed) {
  PermutedMesh out;
  const std::size_t n = mesh.n_vertices();
  out.new_id.resize(n);
  std::iota(out.new_id.begin(), out.new_id.end(), 0u);
  Rng rng(seed);
  for (std::size_t i = n; i > 1; --i) std::swap(out.new_id[i - 1], out.new_id[rng.below(static_cast<std::uint32_t>(i))]);
  out.mesh.positions.resize(n);
  for (std::size_t v = 0; v < n; ++v) out.mesh.positions[out.new_id[v]] = mesh.positions[v];
  out.mesh.triangles.reserve(mesh.n_faces());
  for (const Triangle& t : mesh.triangles) {
    out.mesh.triangles.push_back({out.new_id[t[0]], out.new_id[t[1]], out.new_id[t[2]]});
  }
  return out;
}

}  // namespace isocorr
