#include "isocorr/matching/anchor_hypotheses.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "isocorr/util/parallel.h"

namespace isocorr {
namespace {

constexpr std::size_t kMaxTuples = 200000;
constexpr std::size_t kScoredTuples = 1000;

bool exact_pair(const SampleSet& part, const DistanceBounds& bounds, std::uint32_t a, std::uint32_t b) {
  const double d = part.distance(a, b);
  return bounds.lower(d, a, b) >= d;
}

}  // namespace

std::vector<std::uint32_t> anchor_samples(const SampleSet& part, const DistanceBounds& bounds) {
  std::vector<std::uint32_t> anchors;
  const std::size_t n = part.size();
  if (bounds.exact() || n < 3) return anchors;
  const std::vector<float>& margin = bounds.margins();
  const double spacing = part.median_spacing();
  std::uint32_t first = 0;
  for (std::uint32_t i = 1; i < n; ++i) {
    if (margin[i] > margin[first]) first = i;
  }
  anchors.push_back(first);
  while (anchors.size() < kAnchors) {
    double best = -1;
    std::uint32_t next = 0;
    for (std::uint32_t i = 0; i < n; ++i) {
      if (margin[i] < spacing || std::find(anchors.begin(), anchors.end(), i) != anchors.end()) continue;
      double nearest = std::numeric_limits<double>::infinity();
      bool exact = true;
      for (const std::uint32_t a : anchors) {
        nearest = std::min(nearest, static_cast<double>(part.distance(a, i)));
        exact = exact && exact_pair(part, bounds, a, i);
      }
      if (exact && nearest > best) {
        best = nearest;
        next = i;
      }
    }
    if (best < spacing) break;  // nothing eligible, or only samples beside the anchors
    anchors.push_back(next);
  }
  if (anchors.size() < 3) anchors.clear();
  return anchors;
}

std::vector<BijectionCandidate> anchor_hypotheses(const SampleSet& part, const DistanceBounds& bounds,
                                                  const SampleSet& whole, double tau, std::size_t count,
                                                  unsigned threads) {
  std::vector<BijectionCandidate> out;
  const std::vector<std::uint32_t> anchors = anchor_samples(part, bounds);
  const std::size_t k = anchors.size();
  if (k == 0 || count == 0) return out;
  const std::size_t m = whole.size(), n = part.size();
  // Consistent tuples, depth first in sample order (deterministic): x[p] matches anchor p.
  struct Tuple {
    std::vector<std::uint32_t> x;
    double residual = 0;  // mean |d_W - D| over the anchors' pairs
  };
  std::vector<Tuple> tuples;
  std::vector<std::uint32_t> x(k);
  // Each first image gets its share of the tuples, so that a cap does not favour low ids.
  const std::size_t per_first = std::max<std::size_t>(1, kMaxTuples / m);
  std::size_t first_end = 0;
  const auto extend = [&](auto&& self, std::size_t depth, double residual) -> void {
    if (tuples.size() >= first_end) return;
    if (depth == k) {
      tuples.push_back({x, residual / static_cast<double>(k * (k - 1) / 2)});
      return;
    }
    for (std::uint32_t c = 0; c < m; ++c) {
      double added = 0;
      bool fits = true;
      for (std::size_t p = 0; p < depth && fits; ++p) {
        if (x[p] == c) {
          fits = false;
          break;
        }
        const double diff = std::abs(static_cast<double>(whole.distance(x[p], c)) - part.distance(anchors[p], anchors[depth]));
        fits = diff <= tau;
        added += diff;
      }
      if (!fits) continue;
      x[depth] = c;
      self(self, depth + 1, residual + added);
    }
  };
  for (std::uint32_t c = 0; c < m; ++c) {
    x[0] = c;
    first_end = tuples.size() + per_first;
    extend(extend, 1, 0.0);
  }
  if (tuples.empty()) return out;
  std::vector<std::size_t> order(tuples.size());
  std::iota(order.begin(), order.end(), 0);
  const auto by_residual = [&](std::size_t a, std::size_t b) {
    return tuples[a].residual < tuples[b].residual || (tuples[a].residual == tuples[b].residual && a < b);
  };
  const std::size_t scored = std::min(order.size(), kScoredTuples);
  std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(scored), order.end(), by_residual);
  order.resize(scored);
  // Each part sample placed where its distances to the anchors fit best, then the placement
  // judged as a whole: the mean residual over every pair of the part's samples, so that a
  // hypothesis must fit the part's distances everywhere, not only to the anchors.
  std::vector<double> score(scored, 0.0);
  // The interval of each part sample's distance to each anchor (distance_bounds.h): a whole
  // distance t is off by max(t - d, lo - t, 0), branch-free, the residual's own value.
  std::vector<double> d_to(n * k), lo_to(n * k);
  for (std::uint32_t i = 0; i < n; ++i) {
    for (std::size_t p = 0; p < k; ++p) {
      d_to[i * k + p] = part.distance(i, anchors[p]);
      lo_to[i * k + p] = bounds.lower(d_to[i * k + p], i, anchors[p]);
    }
  }
  // Hypotheses are scored independently, so over the threads (the same scores on any number).
  parallel_for(scored, threads, [&](std::size_t first, std::size_t last) {
    std::vector<std::uint32_t> place(n);
    std::vector<double> cost(m);
    for (std::size_t h = first; h < last; ++h) {
      const Tuple& t = tuples[order[h]];
      for (std::uint32_t i = 0; i < n; ++i) {
        std::fill(cost.begin(), cost.end(), 0.0);
        for (std::size_t p = 0; p < k; ++p) {
          const double d = d_to[i * k + p], lo = lo_to[i * k + p];
          const auto row = whole.row(t.x[p]);  // symmetric: row x_p holds the distances to x_p
          for (std::size_t j = 0; j < m; ++j) {
            const double w = row[j];
            cost[j] += std::max(std::max(w - d, lo - w), 0.0);
          }
        }
        place[i] = static_cast<std::uint32_t>(std::min_element(cost.begin(), cost.end()) - cost.begin());
      }
      double total = 0;
      for (std::uint32_t i = 0; i < n; ++i) {
        for (std::uint32_t l = 0; l < n; ++l) {
          if (l != i) total += bounds.residual(part.distance(i, l), i, l, whole.distance(place[i], place[l]));
        }
      }
      score[h] = total / static_cast<double>(n * (n - 1));
    }
  });
  std::vector<std::size_t> rank(scored);
  std::iota(rank.begin(), rank.end(), 0);
  std::stable_sort(rank.begin(), rank.end(), [&](std::size_t a, std::size_t b) { return score[a] < score[b]; });
  for (std::size_t r = 0; r < rank.size() && out.size() < count; ++r) {
    const Tuple& t = tuples[order[rank[r]]];
    BijectionCandidate c;
    for (std::size_t p = 0; p < k; ++p) c.pairs.push_back({anchors[p], t.x[p]});
    c.d_iso = score[rank[r]];
    out.push_back(std::move(c));
  }
  return out;
}

}  // namespace isocorr
