#include "isocorr/descriptors/disk_area_profile.h"

#include "isocorr/util/parallel.h"
#include "isocorr/util/vec3.h"

#include <cmath>
#include <cstddef>
#include <numbers>

namespace isocorr {

namespace {
constexpr std::size_t kRadii = std::size(kDiskProfileRadii);
}

std::vector<double> barycentric_vertex_areas(const TriangleMesh& mesh) {
  std::vector<double> area(mesh.n_vertices(), 0.0);
  for (const Triangle& t : mesh.triangles) {
    const Vec3& a = mesh.positions[t[0]];
    const double third = norm(cross(sub(mesh.positions[t[1]], a), sub(mesh.positions[t[2]], a))) / 6.0;
    for (std::uint32_t id : t) area[id] += third;
  }
  return area;
}

std::vector<float> disk_area_profiles(std::span<const double> vertex_areas, const GeodesicRows& rows,
                                      double diameter, unsigned threads) {
  std::vector<float> out(rows.n_rows() * kRadii, 0.0f);
  double limit[kRadii];
  for (std::size_t k = 0; k < kRadii; ++k) limit[k] = kDiskProfileRadii[k] * diameter;
  parallel_for(rows.n_rows(), threads, [&](std::size_t first, std::size_t last) {
    for (std::size_t r = first; r < last; ++r) {
      const auto row = rows.row(r);
      double sum[kRadii] = {};
      for (std::size_t v = 0; v < row.size() && v < vertex_areas.size(); ++v) {
        const double d = row[v];
        if (d >= limit[kRadii - 1]) continue;
        for (std::size_t k = 0; k < kRadii; ++k) {
          if (d < limit[k]) sum[k] += vertex_areas[v];
        }
      }
      for (std::size_t k = 0; k < kRadii; ++k) {
        out[r * kRadii + k] = static_cast<float>(sum[k] / (std::numbers::pi * limit[k] * limit[k]));
      }
    }
  });
  return out;
}

double disk_profile_mismatch(std::span<const float> a, std::span<const float> b) {
  const std::size_t n = std::min(a.size(), b.size()) / kRadii;
  if (n == 0) return 0.0;
  double total = 0;
  for (std::size_t i = 0; i < n * kRadii; ++i) total += std::abs(static_cast<double>(a[i]) - b[i]);
  return total / static_cast<double>(n * kRadii);
}

}  // namespace isocorr
