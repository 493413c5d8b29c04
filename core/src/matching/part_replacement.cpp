#include "isocorr/matching/part_replacement.h"

#include <algorithm>
#include <vector>

#include "isocorr/matching/landmark_placement.h"
#include "isocorr/util/parallel.h"

namespace isocorr {

PartReplacement replace_by_bounds(const SampleSet& part, const DistanceBounds& bounds, double diameter,
                                  const EdgeGraph& graph, const DistanceSolver& solver, GeodesicRows& rows,
                                  unsigned threads) {
  PartReplacement out;
  const std::size_t n = part.size();
  if (bounds.exact() || rows.n_rows() != n || n < kMinPlacementAnchors + 1 || !(diameter > 0)) return out;
  const std::size_t v_count = rows.n_vertices();
  const float inv = static_cast<float>(1.0 / diameter);
  std::vector<float> cost(v_count);
  std::vector<std::uint32_t> taken(v_count, 0);  // matches whose image each vertex is
  for (std::size_t i = 0; i < n; ++i) ++taken[rows.source(i)];
  std::vector<float> hi(n), lo(n);
  const double spacing = part.median_spacing();
  for (std::size_t round = 0; round < kMaxReplacementRounds; ++round) {
    ++out.rounds;
    std::size_t moved = 0;
    for (std::uint32_t i = 0; i < n; ++i) {
      for (std::uint32_t j = 0; j < n; ++j) {
        hi[j] = static_cast<float>(part.distance(i, j));
        lo[j] = static_cast<float>(bounds.lower(part.distance(i, j), i, j));
      }
      // Each vertex's cost summed over j in order (the same sums on any thread count): what
      // residual() measures, above the part's distance or below the least a cut path allows.
      parallel_for(v_count, threads, [&](std::size_t b, std::size_t e) {
        std::fill(cost.begin() + static_cast<std::ptrdiff_t>(b), cost.begin() + static_cast<std::ptrdiff_t>(e), 0.0f);
        for (std::uint32_t j = 0; j < n; ++j) {
          if (j == i) continue;
          const float* row = rows.row(j).data();
          const float h = hi[j], l = lo[j];
          for (std::size_t v = b; v < e; ++v) {
            const float t = row[v] * inv;
            cost[v] += DistanceBounds::outside(t, l, h);
          }
        }
      });
      const std::uint32_t here = rows.source(i);
      std::uint32_t best = here;
      for (std::uint32_t v = 0; v < v_count; ++v) {
        if (!taken[v] && cost[v] < cost[best]) best = v;
      }
      if (best == here || !(cost[here] > kInconsistentFactor * cost[best]) ||
          !(rows.row(i)[best] * inv > spacing)) {
        continue;
      }
      --taken[here];
      ++taken[best];
      rows.recompute(i, graph, solver, best);
      ++moved;
    }
    out.moves += moved;
    if (moved == 0) break;
  }
  return out;
}

}  // namespace isocorr
