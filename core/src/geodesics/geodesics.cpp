#include "isocorr/geodesics/geodesics.h"

#include "isocorr/geodesics/distance_solver.h"

#include <bit>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>

namespace isocorr {

namespace {

// The bits of a non-negative float, which order like its value: the queues' keys.
std::uint32_t bits_of(float f) {
  std::uint32_t b;
  std::memcpy(&b, &f, sizeof b);
  return b;
}

// Dijkstra over `out`, which holds an upper bound of every distance on entry (kUnreachable:
// none); only vertices the source brings below their bound are settled. `neighbors(v)` gives
// v's adjacency in the numbering of `out`.
template <class Neighbors>
void dijkstra_below(const Neighbors& neighbors, std::uint32_t source, std::span<float> out, DijkstraWorkspace& work) {
  // The row itself holds the tentative distances (float, mesh units): float sums over a few
  // hundred edges stay within ~1e-5 relative, far below what any result can notice, and half
  // the memory traffic of doubles.
  auto& buckets = work.buckets;
  for (auto& b : buckets) b.clear();
  // Monotone radix heap on the float bits: for non-negative floats the bits order like the
  // values, and every pushed key is at least the last popped one (a relaxation adds a
  // non-negative length). Entries whose key no longer equals the vertex's distance are stale.
  std::uint32_t last = 0;
  std::size_t size = 1;
  const auto bucket_of = [&last](std::uint32_t k) {
    return static_cast<std::size_t>(k == last ? 0 : 32 - std::countl_zero(k ^ last));
  };
  out[source] = 0.0f;
  buckets[0].emplace_back(0u, source);
  while (size > 0) {
    if (buckets[0].empty()) {
      // Refill bucket 0 from the first non-empty bucket: its minimum becomes `last`, and
      // every entry moves to a strictly lower bucket.
      std::size_t b = 1;
      while (buckets[b].empty()) ++b;
      std::uint32_t lowest = buckets[b].front().first;
      for (const auto& e : buckets[b]) lowest = std::min(lowest, e.first);
      last = lowest;
      for (const auto& e : buckets[b]) buckets[bucket_of(e.first)].push_back(e);
      buckets[b].clear();
    }
    const auto [k, v] = buckets[0].back();
    buckets[0].pop_back();
    --size;
    const float d = out[v];
    if (k != bits_of(d)) continue;  // stale entry: v was improved after this push
    for (const auto& nb : neighbors(v)) {
      const float nd = d + nb.length;
      if (nd < out[nb.vertex]) {
        out[nb.vertex] = nd;
        const std::uint32_t key = bits_of(nd);
        buckets[bucket_of(key)].emplace_back(key, nb.vertex);
        ++size;
      }
    }
  }
}

// Dijkstra with a bucket queue of width `width` (Dial's algorithm, label-correcting inside a
// bucket): keys in [k w, (k + 1) w) share bucket k mod B. A vertex improved by another of its
// own bucket is processed again. Every vertex ends at min over neighbours u of fl(d(u) + w),
// the same fixed point as the heap's order gives, so the rows are the same bit for bit.
// Needs B > longest edge / width + 1, a power of two (a slot is then a mask away from its key);
// a larger B leaves every bucket's contents, and so the order of the work, as it was.
template <class Neighbors>
void dial_below(const Neighbors& neighbors, std::uint32_t source, std::span<float> out, DijkstraWorkspace& work,
                float width, std::size_t n_buckets) {
  auto& buckets = work.dial;
  if (buckets.size() < n_buckets) buckets.resize(n_buckets);
  const std::size_t slot = n_buckets - 1;
  const float inv = 1.0f / width;
  out[source] = 0.0f;
  buckets[0].emplace_back(0u, source);
  std::size_t size = 1;
  for (std::size_t k = 0; size > 0; ++k) {
    auto& bucket = buckets[k & slot];
    while (!bucket.empty()) {
      const auto [key, v] = bucket.back();
      bucket.pop_back();
      --size;
      const float d = out[v];
      if (key != bits_of(d)) continue;  // stale entry: v was improved after this push
      for (const auto& nb : neighbors(v)) {
        const float nd = d + nb.length;
        if (nd < out[nb.vertex]) {
          out[nb.vertex] = nd;
          const auto b = static_cast<std::size_t>(nd * inv);
          buckets[(b < k ? k : b) & slot].emplace_back(bits_of(nd), nb.vertex);
          ++size;
        }
      }
    }
  }
}

// The bucket queue when the graph has a width for it, else the heap.
template <class Neighbors>
void search_below(const EdgeGraph& graph, const Neighbors& neighbors, std::uint32_t source, std::span<float> out,
                  DijkstraWorkspace& work) {
  if (graph.dijkstra_buckets() > 0) {
    dial_below(neighbors, source, out, work, graph.dijkstra_bucket_width(), graph.dijkstra_buckets());
  } else {
    dijkstra_below(neighbors, source, out, work);
  }
}

}  // namespace

void dijkstra(const EdgeGraph& graph, std::uint32_t source, std::span<float> out,
              DijkstraWorkspace& work) {
  if (graph.has_search_order()) {
    std::vector<float>& ranked = work.ranked;
    ranked.assign(graph.n_vertices(), kUnreachable);
    search_below(graph, [&graph](std::uint32_t r) { return graph.search_neighbors(r); }, graph.search_rank(source),
                 ranked, work);
    for (std::uint32_t r = 0; r < ranked.size(); ++r) out[graph.search_vertex(r)] = ranked[r];
    return;
  }
  std::fill(out.begin(), out.end(), kUnreachable);
  search_below(graph, [&graph](std::uint32_t v) { return graph.neighbors(v); }, source, out, work);
}

void dijkstra_lower(const EdgeGraph& graph, std::uint32_t source, std::span<float> bound, DijkstraWorkspace& work) {
  if (!(bound[source] > 0.0f)) return;
  search_below(graph, [&graph](std::uint32_t v) { return graph.neighbors(v); }, source, bound, work);
}

std::span<float> GeodesicRows::append(std::uint32_t source) {
  sources_.push_back(source);
  data_.resize(data_.size() + n_vertices_);
  return mutable_row(sources_.size() - 1);
}

void GeodesicRows::append(std::uint32_t source, std::span<const float> distances) {
  sources_.push_back(source);
  data_.insert(data_.end(), distances.begin(), distances.end());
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

void GeodesicRows::compute(const EdgeGraph& graph, const DistanceSolver& solver, std::uint32_t source) {
  auto row = append(source);
  solver.distances(graph, source, row);
}

void GeodesicRows::recompute(std::size_t r, const EdgeGraph& graph, const DistanceSolver& solver,
                             std::uint32_t source) {
  sources_[r] = source;
  solver.distances(graph, source, mutable_row(r));
}

void GeodesicRows::compute(const EdgeGraph& graph, const DistanceSolver& solver,
                           std::span<const std::uint32_t> sources, unsigned threads) {
  const std::size_t first = sources_.size();
  sources_.insert(sources_.end(), sources.begin(), sources.end());
  data_.resize(sources_.size() * n_vertices_);
  std::vector<std::span<float>> out;
  out.reserve(sources.size());
  for (std::size_t k = 0; k < sources.size(); ++k) out.push_back(mutable_row(first + k));
  solver.distances(graph, sources, out, threads);
}

void GeodesicRows::recompute(std::span<const std::size_t> rows, const EdgeGraph& graph, const DistanceSolver& solver,
                             std::span<const std::uint32_t> sources, unsigned threads) {
  std::vector<std::span<float>> out;
  out.reserve(rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    sources_[rows[k]] = sources[k];
    out.push_back(mutable_row(rows[k]));
  }
  solver.distances(graph, sources, out, threads);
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
                          const GeodesicRows& fps_rows, DijkstraWorkspace& work, const DistanceSolver* solver) {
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
    if (solver) {
      solver->distances(graph, v, row);
    } else {
      dijkstra(graph, v, row, work);
    }
    const auto [value, at] = finite_max(row);
    if (value <= m * (1 + 1e-12)) break;
    m = value;
    v = static_cast<std::uint32_t>(at);
  }
  return m;
}

}  // namespace isocorr
