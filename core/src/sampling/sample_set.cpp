#include "isocorr/sampling/sample_set.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_set>

namespace isocorr {

SampleSet SampleSet::from_rows(const GeodesicRows& rows, std::size_t n, double diameter) {
  SampleSet s;
  s.vertices_.assign(rows.sources().begin(), rows.sources().begin() + static_cast<std::ptrdiff_t>(n));
  s.diameter_ = diameter;
  s.d_.assign(n * n, 0.0f);
  const double inv = 1.0 / diameter;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      const double a = rows.row(i)[s.vertices_[j]], b = rows.row(j)[s.vertices_[i]];
      const auto v = static_cast<float>(0.5 * (a + b) * inv);
      s.d_[i * n + j] = v;
      s.d_[j * n + i] = v;
    }
  }
  return s;
}

SampleSet SampleSet::prefix(std::size_t k) const {
  const std::size_t n = vertices_.size();
  k = std::min(k, n);
  SampleSet s;
  s.vertices_.assign(vertices_.begin(), vertices_.begin() + static_cast<std::ptrdiff_t>(k));
  s.diameter_ = diameter_;
  s.d_.resize(k * k);
  for (std::size_t i = 0; i < k; ++i) std::copy_n(d_.data() + i * n, k, s.d_.data() + i * k);
  return s;
}

double SampleSet::median_spacing() const {
  const std::size_t n = vertices_.size();
  if (n < 2) return 0.0;
  std::vector<float> nearest(n, std::numeric_limits<float>::infinity());
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      if (j != i) nearest[i] = std::min(nearest[i], distance(i, j));
    }
  }
  std::nth_element(nearest.begin(), nearest.begin() + static_cast<std::ptrdiff_t>(n / 2), nearest.end());
  return nearest[n / 2];
}

Result<SampleSet> SampleSet::from_matrix(std::vector<std::uint32_t> vertices,
                                         std::span<const double> distances, double diameter,
                                         std::size_t n_vertices) {
  const std::size_t n = vertices.size();
  if (n < 3) return invalid_argument("need at least 3 samples, got " + std::to_string(n));
  if (distances.size() != n * n) {
    return invalid_argument("distance matrix has " + std::to_string(distances.size()) +
                            " entries; " + std::to_string(n) + " samples need " +
                            std::to_string(n * n));
  }
  std::unordered_set<std::uint32_t> seen;
  for (std::size_t i = 0; i < n; ++i) {
    if (n_vertices != 0 && vertices[i] >= n_vertices) {
      return invalid_argument("sample " + std::to_string(i) + " is vertex " +
                              std::to_string(vertices[i]) + ", but the mesh has " +
                              std::to_string(n_vertices) + " vertices");
    }
    if (!seen.insert(vertices[i]).second) {
      return invalid_argument("vertex " + std::to_string(vertices[i]) + " is sampled twice");
    }
  }
  double largest = 0;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      const double v = distances[i * n + j];
      const std::string at = "(" + std::to_string(i) + ", " + std::to_string(j) + ")";
      if (!std::isfinite(v)) return invalid_argument("distance " + at + " is not finite");
      if (v < 0) return invalid_argument("distance " + at + " is negative");
      if (i == j && v != 0) return invalid_argument("diagonal entry " + at + " is not zero");
      if (i != j && v == 0) return invalid_argument("samples " + std::to_string(i) + " and " + std::to_string(j) + " are at distance zero");
      const double w = distances[j * n + i];
      if (std::abs(v - w) > 1e-3 * std::max(v, w)) {
        return invalid_argument("distance matrix is not symmetric at " + at);
      }
      largest = std::max(largest, v);
    }
  }
  if (!std::isfinite(diameter)) return invalid_argument("normaliser is not finite");
  if (diameter <= 0) diameter = largest;
  if (diameter < largest * (1 - 1e-6)) {
    return invalid_argument("normaliser " + std::to_string(diameter) +
                            " is smaller than the largest distance " + std::to_string(largest));
  }
  SampleSet s;
  s.vertices_ = std::move(vertices);
  s.diameter_ = diameter;
  s.d_.resize(n * n);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      s.d_[i * n + j] = static_cast<float>(0.5 * (distances[i * n + j] + distances[j * n + i]) / diameter);
    }
  }
  return s;
}

}  // namespace isocorr
