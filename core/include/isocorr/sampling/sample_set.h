// A shape reduced to what the genetic algorithm needs: N sample vertices and the N x N matrix
// of geodesic distances among them, normalised by the shape's maximum geodesic distance.
// Built from a mesh (shape_preparation.h) or from a matrix a client computed earlier.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "isocorr/geodesics/geodesics.h"
#include "isocorr/util/status.h"

namespace isocorr {

class SampleSet {
 public:
  SampleSet() = default;

  // From the first n rows of `rows` (sources = samples): entry (i, j) is the mean of
  // rows[i][sample j] and rows[j][sample i], divided by `diameter` (mesh units, > 0).
  static SampleSet from_rows(const GeodesicRows& rows, std::size_t n, double diameter);

  // From caller-supplied data: N vertex ids (bounded by `n_vertices` when it is non-zero),
  // an N x N row-major matrix of raw distances, and the normaliser (<= 0: the largest entry).
  // Fails with kInvalidArgument naming the problem: size mismatch, fewer than 3 samples,
  // repeated or out-of-range ids, a negative, non-finite or non-zero-diagonal entry, an
  // asymmetric pair (relative difference above 1e-3), or two samples at distance zero.
  static Result<SampleSet> from_matrix(std::vector<std::uint32_t> vertices,
                                       std::span<const double> distances, double diameter,
                                       std::size_t n_vertices = 0);

  // The first k samples (k <= size()) with their distances, indices unchanged: of farthest
  // point samples, the sampling at N = k (sample_set: FPS is nested). O(k^2).
  SampleSet prefix(std::size_t k) const;

  std::size_t size() const { return vertices_.size(); }
  const std::vector<std::uint32_t>& vertices() const { return vertices_; }
  std::uint32_t vertex(std::size_t i) const { return vertices_[i]; }
  // Normalised distance between samples i and j (typically in [0, 1]).
  float distance(std::size_t i, std::size_t j) const { return d_[i * vertices_.size() + j]; }
  std::span<const float> row(std::size_t i) const {
    return {d_.data() + i * vertices_.size(), vertices_.size()};
  }
  double diameter() const { return diameter_; }
  // The median over samples of the distance to the nearest other sample (normalised units):
  // the sampling's precision, below which two places cannot be told apart. O(N^2).
  double median_spacing() const;

 private:
  std::vector<std::uint32_t> vertices_;
  std::vector<float> d_;  // N * N, normalised
  double diameter_ = 1.0;
};

}  // namespace isocorr
