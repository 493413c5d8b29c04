#include "isocorr/mesh/edge_graph.h"

#include "isocorr/mesh/mesh_report.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <numeric>

namespace isocorr {
namespace {

// Dijkstra's bucket width, as a fraction of the mean edge length: narrower buckets mean fewer
// vertices processed twice and more empty buckets passed (the widths measured: docs/algorithm.md,
// Speed).
constexpr double kBucketsPerMeanEdge = 8;
// Above this many buckets (a few very long edges) the heap is used instead.
constexpr std::size_t kMaxBuckets = 1 << 16;

// Sorts keys whose values are below 2^bits, least significant digit first (11 bits a pass):
// the same order as std::sort, in a few linear passes. O(keys x bits / 11).
void radix_sort(std::vector<std::uint64_t>& keys, unsigned bits) {
  constexpr unsigned kDigit = 11;
  constexpr std::size_t kBins = std::size_t{1} << kDigit;
  std::vector<std::uint64_t> other(keys.size());
  std::vector<std::size_t> count(kBins);
  for (unsigned shift = 0; shift < bits; shift += kDigit) {
    std::fill(count.begin(), count.end(), 0);
    for (std::uint64_t k : keys) ++count[(k >> shift) & (kBins - 1)];
    std::size_t sum = 0;
    for (std::size_t& c : count) {
      const std::size_t here = c;
      c = sum;
      sum += here;
    }
    for (std::uint64_t k : keys) other[count[(k >> shift) & (kBins - 1)]++] = k;
    keys.swap(other);
  }
}

double distance(const Vec3& a, const Vec3& b) {
  const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

}  // namespace

EdgeGraph EdgeGraph::build(const TriangleMesh& mesh) {
  const std::size_t n = mesh.n_vertices();
  // Every face side as a key (low id << id_bits | high id); sorting groups the sides of one
  // edge, and the run length is the number of faces that share it.
  const auto id_bits = static_cast<unsigned>(std::bit_width(n > 1 ? n - 1 : 1));
  std::vector<std::uint64_t> keys;
  keys.reserve(mesh.n_faces() * 3);
  for (const Triangle& t : mesh.triangles) {
    for (int c = 0; c < 3; ++c) {
      std::uint32_t a = t[static_cast<std::size_t>(c)], b = t[static_cast<std::size_t>((c + 1) % 3)];
      if (a > b) std::swap(a, b);
      keys.push_back((static_cast<std::uint64_t>(a) << id_bits) | b);
    }
  }
  radix_sort(keys, 2 * id_bits);
  const std::uint64_t low_mask = (std::uint64_t{1} << id_bits) - 1;

  EdgeGraph g;
  std::vector<std::uint32_t> degree(n, 0);
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
  edges.reserve(keys.size() / 2 + 1);
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i;
    while (j < keys.size() && keys[j] == keys[i]) ++j;
    const std::size_t faces = j - i;
    const auto a = static_cast<std::uint32_t>(keys[i] >> id_bits);
    const auto b = static_cast<std::uint32_t>(keys[i] & low_mask);
    if (faces == 1) g.boundary_edges_.emplace_back(a, b);
    if (faces >= 3) ++g.nonmanifold_edges_;
    edges.emplace_back(a, b);
    ++degree[a];
    ++degree[b];
    i = j;
  }

  g.offsets_.assign(n + 1, 0);
  for (std::size_t v = 0; v < n; ++v) g.offsets_[v + 1] = g.offsets_[v] + degree[v];
  g.adjacency_.resize(g.offsets_[n]);
  std::vector<std::size_t> fill(g.offsets_.begin(), g.offsets_.end() - 1);
  // Edges come sorted by (a, b) with a < b: a vertex's lower neighbours first (edges where it
  // is b, by ascending a), then its higher ones (where it is a, by ascending b), so each
  // adjacency list is sorted by neighbour id: results never depend on hash or insertion order.
  for (const auto& [a, b] : edges) {
    const double len = distance(mesh.positions[a], mesh.positions[b]);
    g.adjacency_[fill[b]++] = {a, static_cast<float>(len)};
  }
  for (const auto& [a, b] : edges) {
    const double len = distance(mesh.positions[a], mesh.positions[b]);
    g.adjacency_[fill[a]++] = {b, static_cast<float>(len)};
  }

  {
    double sum = 0;
    float longest = 0;
    for (const Neighbor& nb : g.adjacency_) {
      sum += nb.length;
      longest = std::max(longest, nb.length);
    }
    const double mean = g.adjacency_.empty() ? 0.0 : sum / static_cast<double>(g.adjacency_.size());
    const auto width = static_cast<float>(mean / kBucketsPerMeanEdge);
    if (width > 0 && longest / width < static_cast<float>(kMaxBuckets)) {
      g.bucket_width_ = width;
      g.buckets_ = std::bit_ceil(static_cast<std::size_t>(longest / width) + 2);
    }
  }

  // Components by breadth-first search, in order of their lowest vertex id.
  constexpr std::uint32_t kNone = ~std::uint32_t{0};
  std::vector<std::uint32_t> raw(n, kNone);
  std::vector<std::size_t> sizes;
  // One queue for all components: together, the vertices in breadth-first order.
  std::vector<std::uint32_t> queue;
  queue.reserve(n);
  for (std::uint32_t s = 0; s < n; ++s) {
    if (raw[s] != kNone) continue;
    const auto label = static_cast<std::uint32_t>(sizes.size());
    const std::size_t first = queue.size();
    queue.push_back(s);
    raw[s] = label;
    for (std::size_t q = first; q < queue.size(); ++q) {
      for (const Neighbor& nb : g.neighbors(queue[q])) {
        if (raw[nb.vertex] == kNone) {
          raw[nb.vertex] = label;
          queue.push_back(nb.vertex);
        }
      }
    }
    sizes.push_back(queue.size() - first);
  }
  std::size_t far = 0;
  for (const auto& [a, b] : edges) far += b - a > kFarIds ? 1 : 0;
  if (2 * far > edges.size()) {
    g.search_vertex_ = queue;
    g.search_rank_.resize(n);
    for (std::uint32_t r = 0; r < n; ++r) g.search_rank_[queue[r]] = r;
    g.search_offsets_.assign(n + 1, 0);
    g.search_adjacency_.reserve(g.adjacency_.size());
    for (std::uint32_t r = 0; r < n; ++r) {
      for (const Neighbor& nb : g.neighbors(queue[r])) g.search_adjacency_.push_back({g.search_rank_[nb.vertex], nb.length});
      g.search_offsets_[r + 1] = g.search_adjacency_.size();
      std::sort(g.search_adjacency_.begin() + static_cast<std::ptrdiff_t>(g.search_offsets_[r]), g.search_adjacency_.end(),
                [](const Neighbor& x, const Neighbor& y) { return x.vertex < y.vertex; });
    }
  }
  // Relabel: largest first; stable, so equal sizes keep lowest-id order.
  std::vector<std::uint32_t> order(sizes.size());
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::uint32_t x, std::uint32_t y) { return sizes[x] > sizes[y]; });
  std::vector<std::uint32_t> rank(sizes.size());
  for (std::uint32_t r = 0; r < order.size(); ++r) rank[order[r]] = r;
  g.component_.resize(n);
  for (std::size_t v = 0; v < n; ++v) g.component_[v] = rank[raw[v]];
  g.component_sizes_.resize(sizes.size());
  for (std::size_t r = 0; r < order.size(); ++r) g.component_sizes_[r] = sizes[order[r]];
  return g;
}

MeshReport analyze_mesh(const TriangleMesh& mesh, const EdgeGraph& graph) {
  MeshTopology topology;
  topology.n_components = graph.n_components();
  topology.largest_component_size = graph.n_components() ? graph.component_size(0) : 0;
  topology.boundary_edges = graph.n_boundary_edges();
  topology.nonmanifold_edges = graph.n_nonmanifold_edges();
  for (std::uint32_t v = 0; v < mesh.n_vertices(); ++v) {
    if (graph.neighbors(v).empty()) ++topology.unreferenced_vertices;
  }
  return analyze_mesh(mesh, topology);
}

}  // namespace isocorr
