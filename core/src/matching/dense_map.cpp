#include "isocorr/matching/dense_map.h"

#include "isocorr/matching/matcher.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numeric>

#include "isocorr/util/parallel.h"

namespace isocorr {

Result<std::vector<std::int64_t>> dense_map(const GeodesicRows& source_rows, double source_diameter,
                                            const EdgeGraph& target_graph, const GeodesicRows& target_rows,
                                            double target_diameter, const DenseMapOptions& options,
                                            const CancelToken* cancel) {
  const std::size_t n = source_rows.n_rows();
  if (n == 0 || target_rows.n_rows() != n) {
    return invalid_argument("dense map needs one source and one target row per match");
  }
  if (target_rows.n_vertices() != target_graph.n_vertices()) {
    return invalid_argument("dense map: target rows do not belong to the target mesh");
  }
  if (!(source_diameter > 0) || !(target_diameter > 0)) return invalid_argument("dense map: diameters must be positive");
  const std::size_t k = std::clamp<std::size_t>(options.anchors, 1, n);
  const std::size_t starts = std::clamp<std::size_t>(options.starts, 1, k);
  const std::size_t vs = source_rows.n_vertices();
  const double inv_s = 1.0 / source_diameter, inv_t = 1.0 / target_diameter;
  std::vector<std::int64_t> image(vs, -1);
  std::atomic<bool> stopped{false};

  parallel_for(vs, options.threads, [&](std::size_t begin, std::size_t end) {
    std::vector<std::uint32_t> order(n);
    std::vector<double> a(k);
    std::vector<std::uint32_t> anchor(k);
    for (std::size_t v = begin; v < end; ++v) {
      if ((v & 1023) == 0 && cancel && cancel->stop_requested()) {
        stopped = true;
        return;
      }
      std::iota(order.begin(), order.end(), 0u);
      const auto dist = [&](std::uint32_t i) { return source_rows.row(i)[v]; };
      std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(k), order.end(),
                        [&](std::uint32_t x, std::uint32_t y) { return dist(x) < dist(y) || (dist(x) == dist(y) && x < y); });
      if (dist(order[0]) == kUnreachable) continue;
      for (std::size_t q = 0; q < k; ++q) {
        anchor[q] = order[q];
        a[q] = dist(order[q]) * inv_s;
      }
      const auto cost = [&](std::uint32_t w) {
        double c = 0;
        for (std::size_t q = 0; q < k; ++q) c += std::abs(a[q] - target_rows.row(anchor[q])[w] * inv_t);
        return c;
      };
      double best_cost = std::numeric_limits<double>::infinity();
      std::uint32_t best = 0;
      for (std::size_t s = 0; s < starts; ++s) {
        std::uint32_t w = target_rows.source(anchor[s]);
        double c = cost(w);
        for (;;) {
          std::uint32_t next = w;
          double next_cost = c;
          for (const auto& nb : target_graph.neighbors(w)) {
            const double cn = cost(nb.vertex);
            if (cn < next_cost) {
              next_cost = cn;
              next = nb.vertex;
            }
          }
          if (next == w) break;
          w = next;
          c = next_cost;
        }
        if (c < best_cost || (c == best_cost && w < best)) {
          best_cost = c;
          best = w;
        }
      }
      image[v] = best;
    }
  });
  if (stopped) {
    return Error{cancel->cancelled() ? ErrorCode::kCancelled : ErrorCode::kDeadlineExceeded, "dense map stopped"};
  }
  return image;
}

Result<std::vector<std::int64_t>> dense_map_of_match(const MatchSpace& space, const MatchResult& result,
                                                     const GeodesicRows& final_target_rows, bool drop_outliers,
                                                     const DenseMapOptions& options, const CancelToken* cancel) {
  if (!space.source_shape() || !space.target_shape()) {
    return invalid_argument("a dense map needs meshes, not only distance matrices");
  }
  if (space.coarse() || final_target_rows.n_rows() != result.matches.size()) {
    return invalid_argument("a dense map needs the whole map (not landmarks)");
  }
  // Rows of the kept matches, row i of both sides belonging to the same match.
  const GeodesicRows& sample_rows = space.ga_source_rows();
  GeodesicRows source_rows(sample_rows.n_vertices()), target_rows(final_target_rows.n_vertices());
  source_rows.reserve(result.matches.size());
  target_rows.reserve(result.matches.size());
  for (std::size_t i = 0; i < result.matches.size(); ++i) {
    const Match& m = result.matches[i];
    if (drop_outliers && m.outlier) continue;
    source_rows.append(sample_rows.source(m.sample), sample_rows.row(m.sample));
    target_rows.append(final_target_rows.source(i), final_target_rows.row(i));
  }
  return dense_map(source_rows, space.ga_source_diameter(), space.target_shape()->graph, target_rows,
                   space.ga_target_diameter(), options, cancel);
}

}  // namespace isocorr
