#include "isocorr/geodesics/distance_solver.h"

#include <algorithm>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

#include "isocorr/geodesics/geodesics.h"
#include "isocorr/util/bulk_allocator.h"
#include "isocorr/util/parallel.h"

namespace isocorr {

const char* geodesic_method_name(GeodesicMethod method) {
  switch (method) {
    case GeodesicMethod::kHeat: return "heat";
    case GeodesicMethod::kHybrid: return "hybrid";
    case GeodesicMethod::kDijkstra: break;
  }
  return "dijkstra";
}

Result<GeodesicMethod> geodesic_method_from_name(std::string_view name) {
  if (name == "dijkstra") return GeodesicMethod::kDijkstra;
  if (name == "heat") return GeodesicMethod::kHeat;
  if (name == "hybrid") return GeodesicMethod::kHybrid;
  return invalid_argument("unknown geodesic method '" + std::string(name) + "' (expected dijkstra, heat or hybrid)");
}

Result<DistanceSolver> DistanceSolver::create(const TriangleMesh& mesh, GeodesicMethod method) {
  DistanceSolver solver;
  if (method == GeodesicMethod::kHeat) {
    auto heat = HeatGeodesics::build(mesh);
    if (!heat) return heat.error();
    solver.heat_ = std::move(*heat);
  }
  return solver;
}

// Rows by source vertex, most recently used first. Their memory is taken from the heap in chunks
// as the cache fills, at most `capacity` rows in all, each chunk's whole 2 MiB pages marked for
// transparent huge pages (bulk_allocator.h): a few faults a chunk instead of one a 4 KiB page of
// every row, and the heap's freed room reused, which a mapping of its own could not do
// (docs/algorithm.md, Speed, the figures). A heap block need not start on a huge-page boundary:
// one of 8 MiB holds at least three whole huge pages.
struct DistanceSolver::RowCache {
  static constexpr std::size_t kChunkBytes = 4 * kBulkHugePageBytes;
  struct Entry {
    std::uint32_t source;
    float* row;
  };
  std::size_t capacity = 0;
  std::mutex mutex;  // guards everything below
  std::list<Entry> entries;
  std::unordered_map<std::uint32_t, std::list<Entry>::iterator> index;
  std::vector<std::unique_ptr<float[]>> chunks;
  std::vector<std::size_t> chunk_rows;  // rows each chunk holds
  std::size_t width = 0;       // floats a row (#V), set by the first row kept
  std::size_t free_slots = 0;  // rows left in the last chunk
  std::size_t hits = 0, misses = 0;

  // Room for one more row of `n` floats while fewer than `capacity` are kept. O(1) amortised;
  // a new chunk holds as many rows as kChunkBytes do (at least 8), never more than capacity left.
  float* new_row(std::size_t n) {
    if (width == 0) width = n;
    if (free_slots == 0) {
      const std::size_t row_bytes = width * sizeof(float);
      const std::size_t left = capacity - entries.size();
      const std::size_t bytes = std::max(8 * row_bytes, kChunkBytes);
      const std::size_t rows = std::min(left, bytes / row_bytes);
      const std::size_t floats = rows * width;
      chunks.emplace_back(new float[floats]);
      advise_huge_pages(chunks.back().get(), floats * sizeof(float));
      chunk_rows.push_back(rows);
      free_slots = rows;
    }
    return chunks.back().get() + (chunk_rows.back() - free_slots--) * width;
  }
};

DistanceSolver DistanceSolver::cached(std::size_t rows) const {
  DistanceSolver out = *this;
  out.cache_ = std::make_shared<RowCache>();
  out.cache_->capacity = rows;
  out.cache_->index.reserve(rows + 1);
  return out;
}

std::size_t DistanceSolver::cache_hits() const {
  if (!cache_) return 0;
  const std::lock_guard<std::mutex> lock(cache_->mutex);
  return cache_->hits;
}

std::size_t DistanceSolver::cache_misses() const {
  if (!cache_) return 0;
  const std::lock_guard<std::mutex> lock(cache_->mutex);
  return cache_->misses;
}

void DistanceSolver::compute(const EdgeGraph& graph, std::span<const std::uint32_t> sources,
                             std::span<const std::span<float>> out, unsigned threads) const {
  const unsigned t = threads == 0 ? default_thread_count() : threads;
  // Fewer heat sources than threads: one call whose solves share the threads; otherwise the
  // sources are spread over the threads in contiguous runs, each solved in blocks on its own.
  if (heat_ && sources.size() < t) {
    heat_->distances(graph, sources, out, t);
    return;
  }
  parallel_for(sources.size(), t, [&](std::size_t b, std::size_t e) {
    if (heat_) {
      heat_->distances(graph, sources.subspan(b, e - b), out.subspan(b, e - b));
      return;
    }
    thread_local DijkstraWorkspace work;
    for (std::size_t r = b; r < e; ++r) dijkstra(graph, sources[r], out[r], work);
  });
}

void DistanceSolver::distances(const EdgeGraph& graph, std::uint32_t source, std::span<float> out) const {
  const std::span<float> rows[1] = {out};
  distances(graph, std::span<const std::uint32_t>(&source, 1), rows, 1);
}

void DistanceSolver::distances(const EdgeGraph& graph, std::span<const std::uint32_t> sources,
                               std::span<const std::span<float>> out, unsigned threads) const {
  if (!cache_ || cache_->capacity == 0) {
    compute(graph, sources, out, threads);
    return;
  }
  RowCache& c = *cache_;
  std::vector<std::uint32_t> missing;
  std::vector<std::span<float>> missing_out;
  {
    const std::lock_guard<std::mutex> lock(c.mutex);
    for (std::size_t r = 0; r < sources.size(); ++r) {
      const auto it = c.index.find(sources[r]);
      if (it == c.index.end()) {
        missing.push_back(sources[r]);
        missing_out.push_back(out[r]);
        continue;
      }
      c.entries.splice(c.entries.begin(), c.entries, it->second);
      std::copy_n(it->second->row, c.width, out[r].begin());
      ++c.hits;
    }
    c.misses += missing.size();
  }
  if (missing.empty()) return;
  compute(graph, missing, missing_out, threads);
  const std::lock_guard<std::mutex> lock(c.mutex);
  for (std::size_t k = 0; k < missing.size(); ++k) {
    if (c.index.count(missing[k])) continue;  // another thread computed it meanwhile
    if (c.entries.size() >= c.capacity) {
      // Reuse the least recently used entry's memory.
      auto last = std::prev(c.entries.end());
      c.index.erase(last->source);
      c.entries.splice(c.entries.begin(), c.entries, last);
    } else {
      c.entries.push_front({missing[k], c.new_row(missing_out[k].size())});
    }
    RowCache::Entry& e = c.entries.front();
    e.source = missing[k];
    std::copy(missing_out[k].begin(), missing_out[k].end(), e.row);
    c.index[missing[k]] = c.entries.begin();
  }
}

}  // namespace isocorr
