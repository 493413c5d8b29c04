#include "isocorr/geodesics.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>

namespace isocorr {

void dijkstra(const EdgeGraph& graph, std::uint32_t source, std::span<float> out,
              DijkstraWorkspace& work) {
  const std::size_t n = graph.n_vertices();
  auto& dist = work.distance;
  dist.assign(n, std::numeric_limits<double>::infinity());
  auto& heap = work.heap;
  heap.clear();
  // Min-heap of 64-bit keys: the bits of a non-negative float order like the float, so
  // (distance bits, vertex) compares as one integer and the vertex id breaks ties, which keeps
  // the settle order deterministic. Distances accumulate in double; a key rounded to float can
  // only make a vertex be popped a little early, and any later improvement re-queues it, so the
  // result is exact. Stale entries are skipped on pop (lazy deletion).
  const auto key = [](double d, std::uint32_t v) {
    const auto f = static_cast<float>(d);
    std::uint32_t bits;
    std::memcpy(&bits, &f, sizeof bits);
    return (std::uint64_t{bits} << 32) | v;
  };
  const auto greater = std::greater<std::uint64_t>();
  dist[source] = 0.0;
  heap.push_back(key(0.0, source));
  while (!heap.empty()) {
    std::pop_heap(heap.begin(), heap.end(), greater);
    const std::uint64_t top = heap.back();
    heap.pop_back();
    const auto v = static_cast<std::uint32_t>(top & 0xffffffffu);
    std::uint32_t bits = static_cast<std::uint32_t>(top >> 32);
    float f;
    std::memcpy(&f, &bits, sizeof f);
    const double d = dist[v];
    if (f > static_cast<float>(d)) continue;  // stale entry
    for (const auto& nb : graph.neighbors(v)) {
      const double nd = d + nb.length;
      if (nd < dist[nb.vertex]) {
        dist[nb.vertex] = nd;
        heap.push_back(key(nd, nb.vertex));
        std::push_heap(heap.begin(), heap.end(), greater);
      }
    }
  }
  for (std::size_t v = 0; v < n; ++v) {
    out[v] = std::isinf(dist[v]) ? kUnreachable : static_cast<float>(dist[v]);
  }
}

std::span<float> GeodesicRows::append(std::uint32_t source) {
  sources_.push_back(source);
  data_.resize(data_.size() + n_vertices_);
  return mutable_row(sources_.size() - 1);
}

void GeodesicRows::compute(const EdgeGraph& graph, std::uint32_t source, DijkstraWorkspace& work) {
  auto row = append(source);
  dijkstra(graph, source, row, work);
}

void GeodesicRows::recompute(std::size_t r, const EdgeGraph& graph, std::uint32_t source,
                             DijkstraWorkspace& work) {
  sources_[r] = source;
  dijkstra(graph, source, mutable_row(r), work);
}

void GeodesicRows::truncate(std::size_t k) {
  if (k >= sources_.size()) return;
  sources_.resize(k);
  data_.resize(k * n_vertices_);
  data_.shrink_to_fit();
}

namespace {

// Largest finite entry of a row and its index (first on ties); {-1, 0} when none.
std::pair<double, std::size_t> finite_max(std::span<const float> row) {
  double best = -1.0;
  std::size_t at = 0;
  for (std::size_t i = 0; i < row.size(); ++i) {
    if (row[i] != kUnreachable && row[i] > best) {
      best = row[i];
      at = i;
    }
  }
  return {best, at};
}

}  // namespace

double reference_diameter(const EdgeGraph& graph, std::span<const float> start_row,
                          const GeodesicRows& fps_rows, DijkstraWorkspace& work) {
  double m = std::max(0.0, finite_max(start_row).first);
  double longest = -1.0;
  std::size_t far_end = 0;
  const std::size_t k = std::min(kReferenceSamples, fps_rows.n_rows());
  for (std::size_t r = 0; r < k; ++r) {
    const auto [value, at] = finite_max(fps_rows.row(r));
    if (value > longest) {
      longest = value;
      far_end = at;
    }
  }
  m = std::max(m, longest);
  if (k == 0) return m;
  std::vector<float> row(graph.n_vertices());
  auto v = static_cast<std::uint32_t>(far_end);
  for (int sweep = 0; sweep < 10; ++sweep) {
    dijkstra(graph, v, row, work);
    const auto [value, at] = finite_max(row);
    if (value <= m * (1 + 1e-12)) break;
    m = value;
    v = static_cast<std::uint32_t>(at);
  }
  return m;
}

}  // namespace isocorr
