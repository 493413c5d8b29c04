#include "isocorr/render/render.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>

namespace isocorr {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

Vector3d to_eigen(const Vec3& p) { return {p[0], p[1], p[2]}; }

Vector3d centroid(const TriangleMesh& m) {
  Vector3d c = Vector3d::Zero();
  for (const Vec3& p : m.positions) c += to_eigen(p);
  return m.positions.empty() ? c : Vector3d(c / static_cast<double>(m.positions.size()));
}

// Rows: screen x, screen y (up), towards the viewer; a proper rotation.
Matrix3d view_frame(const TriangleMesh& m, const Vector3d& c) {
  Matrix3d cov = Matrix3d::Zero();
  for (const Vec3& p : m.positions) {
    const Vector3d d = to_eigen(p) - c;
    cov += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Matrix3d> eig(cov);  // ascending eigenvalues
  const Vector3d up = eig.eigenvectors().col(2), depth = eig.eigenvectors().col(0);
  Matrix3d f;
  f.row(1) = up.transpose();
  f.row(2) = depth.transpose();
  f.row(0) = up.cross(depth).transpose();
  return f;
}

// Rotation R and translation t minimising sum |R q + t - p|^2 over the pairs (Kabsch).
std::pair<Matrix3d, Vector3d> rigid_alignment(const TriangleMesh& source, const TriangleMesh& target,
                                              std::span<const std::pair<std::uint32_t, std::uint32_t>> matches) {
  Vector3d ps = Vector3d::Zero(), pt = Vector3d::Zero();
  std::size_t n = 0;
  for (const auto& [s, t] : matches) {
    if (s >= source.n_vertices() || t >= target.n_vertices()) continue;
    ps += to_eigen(source.positions[s]);
    pt += to_eigen(target.positions[t]);
    ++n;
  }
  if (n < 3) return {Matrix3d::Identity(), centroid(source) - centroid(target)};
  ps /= static_cast<double>(n);
  pt /= static_cast<double>(n);
  Matrix3d h = Matrix3d::Zero();
  for (const auto& [s, t] : matches) {
    if (s >= source.n_vertices() || t >= target.n_vertices()) continue;
    h += (to_eigen(target.positions[t]) - pt) * (to_eigen(source.positions[s]) - ps).transpose();
  }
  Eigen::JacobiSVD<Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Matrix3d d = Matrix3d::Identity();
  d(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
  const Matrix3d r = svd.matrixV() * d * svd.matrixU().transpose();
  return {r, ps - r * pt};
}

struct Projected {
  std::vector<Vector3d> p;  // view coordinates (x right, y up, z towards the viewer)
  double min_x = 0, max_x = 0, min_y = 0, max_y = 0;
};

Projected project(const TriangleMesh& m, const Matrix3d& frame, const Matrix3d& r, const Vector3d& t,
                  const Vector3d& c) {
  Projected out;
  out.p.reserve(m.n_vertices());
  out.min_x = out.min_y = std::numeric_limits<double>::infinity();
  out.max_x = out.max_y = -std::numeric_limits<double>::infinity();
  for (const Vec3& q : m.positions) {
    const Vector3d v = frame * (r * to_eigen(q) + t - c);
    out.p.push_back(v);
    out.min_x = std::min(out.min_x, v.x());
    out.max_x = std::max(out.max_x, v.x());
    out.min_y = std::min(out.min_y, v.y());
    out.max_y = std::max(out.max_y, v.y());
  }
  return out;
}

void rasterize(const TriangleMesh& m, const Projected& pr, std::span<const Rgb> colours, double scale, double ox,
               double oy, Image& image, std::vector<double>& depth) {
  const double cx = 0.5 * (pr.min_x + pr.max_x), cy = 0.5 * (pr.min_y + pr.max_y);
  std::vector<Vector3d> s(pr.p.size());
  for (std::size_t v = 0; v < s.size(); ++v) {
    s[v] = {ox + (pr.p[v].x() - cx) * scale, oy - (pr.p[v].y() - cy) * scale, pr.p[v].z()};
  }
  const auto w = static_cast<double>(image.width), h = static_cast<double>(image.height);
  for (const Triangle& tri : m.triangles) {
    const Vector3d& a = s[tri[0]];
    const Vector3d& b = s[tri[1]];
    const Vector3d& c = s[tri[2]];
    const Vector3d n = (pr.p[tri[1]] - pr.p[tri[0]]).cross(pr.p[tri[2]] - pr.p[tri[0]]);
    const double len = n.norm();
    if (len == 0) continue;
    const double shade = 0.3 + 0.7 * std::abs(n.z()) / len;  // two-sided Lambert, light at the eye
    const double area = (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
    if (area == 0) continue;
    const auto x0 = static_cast<long>(std::max(0.0, std::floor(std::min({a.x(), b.x(), c.x()}))));
    const auto x1 = static_cast<long>(std::min(w - 1, std::ceil(std::max({a.x(), b.x(), c.x()}))));
    const auto y0 = static_cast<long>(std::max(0.0, std::floor(std::min({a.y(), b.y(), c.y()}))));
    const auto y1 = static_cast<long>(std::min(h - 1, std::ceil(std::max({a.y(), b.y(), c.y()}))));
    for (long y = y0; y <= y1; ++y) {
      for (long x = x0; x <= x1; ++x) {
        const double px = static_cast<double>(x) + 0.5, py = static_cast<double>(y) + 0.5;
        const double l0 = ((b.x() - px) * (c.y() - py) - (b.y() - py) * (c.x() - px)) / area;
        const double l1 = ((c.x() - px) * (a.y() - py) - (c.y() - py) * (a.x() - px)) / area;
        const double l2 = 1 - l0 - l1;
        if (l0 < 0 || l1 < 0 || l2 < 0) continue;
        const double z = l0 * a.z() + l1 * b.z() + l2 * c.z();
        const std::size_t idx = static_cast<std::size_t>(y) * image.width + static_cast<std::size_t>(x);
        if (z <= depth[idx]) continue;
        depth[idx] = z;
        const Rgb& c0 = colours[tri[0]];
        const Rgb& c1 = colours[tri[1]];
        const Rgb& c2 = colours[tri[2]];
        auto mix = [&](double u, double v, double t) {
          return static_cast<std::uint8_t>(std::clamp(shade * (l0 * u + l1 * v + l2 * t), 0.0, 255.0));
        };
        image.pixels[idx] = {mix(c0.r, c1.r, c2.r), mix(c0.g, c1.g, c2.g), mix(c0.b, c1.b, c2.b)};
      }
    }
  }
}

}  // namespace

Rgb match_colour(std::size_t index) {
  const double hue = std::fmod(static_cast<double>(index) * 137.50776405, 360.0) / 60.0;
  const double s = 0.85, v = 0.95;
  const double c = v * s, x = c * (1 - std::abs(std::fmod(hue, 2.0) - 1)), m = v - c;
  double r = 0, g = 0, b = 0;
  switch (static_cast<int>(hue)) {
    case 0: r = c; g = x; break;
    case 1: r = x; g = c; break;
    case 2: g = c; b = x; break;
    case 3: g = x; b = c; break;
    case 4: r = x; b = c; break;
    default: r = c; b = x; break;
  }
  const auto to8 = [m](double u) { return static_cast<std::uint8_t>(std::lround(255 * (u + m))); };
  return {to8(r), to8(g), to8(b)};
}

std::vector<Rgb> colour_by_matches(const GeodesicRows& rows, double radius, Rgb base) {
  std::vector<Rgb> colours(rows.n_vertices(), base);
  std::vector<float> nearest(rows.n_vertices(), static_cast<float>(radius));
  for (std::size_t i = 0; i < rows.n_rows(); ++i) {
    const auto row = rows.row(i);
    const Rgb c = match_colour(i);
    for (std::size_t v = 0; v < row.size(); ++v) {
      if (row[v] < nearest[v]) {
        nearest[v] = row[v];
        colours[v] = c;
      }
    }
  }
  return colours;
}

Image render_pair(const TriangleMesh& source, std::span<const Rgb> source_colours, const TriangleMesh& target,
                  std::span<const Rgb> target_colours,
                  std::span<const std::pair<std::uint32_t, std::uint32_t>> matches, const RenderOptions& options) {
  Image image(options.width, options.height, options.background);
  std::vector<double> depth(options.width * options.height, -std::numeric_limits<double>::infinity());
  const Vector3d c = centroid(source);
  const Matrix3d frame = view_frame(source, c);
  const auto [r, t] = rigid_alignment(source, target, matches);
  const Projected ps = project(source, frame, Matrix3d::Identity(), Vector3d::Zero(), c);
  const Projected pt = project(target, frame, r, t, c);
  const double half = static_cast<double>(options.width) / 2, height = static_cast<double>(options.height);
  const double extent_x = std::max(ps.max_x - ps.min_x, pt.max_x - pt.min_x);
  const double extent_y = std::max(ps.max_y - ps.min_y, pt.max_y - pt.min_y);
  const double scale = 0.9 * std::min(half / std::max(extent_x, 1e-12), height / std::max(extent_y, 1e-12));
  if (source_colours.size() == source.n_vertices()) {
    rasterize(source, ps, source_colours, scale, half / 2, height / 2, image, depth);
  }
  if (target_colours.size() == target.n_vertices()) {
    rasterize(target, pt, target_colours, scale, 1.5 * half, height / 2, image, depth);
  }
  return image;
}

}  // namespace isocorr
