// Geodesic distances: single-source Dijkstra on the edge graph, a store of distance rows
// (one row of #V floats per source), and the reference maximum geodesic distance that every
// distance is normalised by.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "isocorr/mesh/edge_graph.h"
#include "isocorr/util/bulk_allocator.h"

namespace isocorr {

inline constexpr float kUnreachable = std::numeric_limits<float>::infinity();

class DistanceSolver;

// Scratch memory for dijkstra(); reuse one per thread to avoid reallocations.
struct DijkstraWorkspace {
  // Radix heap buckets of (float distance bits, vertex); bucket b > 0 holds keys whose highest
  // bit differing from the last popped key is bit b - 1.
  std::array<std::vector<std::pair<std::uint32_t, std::uint32_t>>, 33> buckets;
  // Bucket queue: EdgeGraph::dijkstra_buckets() buckets used as a ring, entries as above.
  std::vector<std::vector<std::pair<std::uint32_t, std::uint32_t>>> dial;
  std::vector<float> ranked;  // distances in the graph's search order (when it has one)
};

// Shortest-path distances from `source` to every vertex, written to `out` (size #V, mesh
// units; kUnreachable for vertices in other components). A bucket queue of the graph's
// bucket width (Dial's algorithm; a vertex improved inside its own bucket is processed again):
// O(E + V + D / width) for a row reaching distance D, about twice as fast as the monotone radix
// heap on the float bits, which serves graphs without a bucket width. Both give the same row
// bit for bit: each distance is the least float sum, taken edge by edge, over the paths to
// it. Searches in the graph's search order when it has one.
void dijkstra(const EdgeGraph& graph, std::uint32_t source, std::span<float> out,
              DijkstraWorkspace& work);

// Lowers `bound` (size #V, one upper bound per vertex, e.g. the distance to the nearest of some
// chosen vertices) to the distance from `source` wherever that is smaller, settling only those
// vertices. Exact: a shortest path to a vertex it lowers runs through lowered vertices only
// (when `bound` is itself a distance function, 1-Lipschitz along edges). Negative bounds are
// never lowered. What farthest point sampling needs per new sample: O(R log R) for the R
// vertices lowered, not O(V).
void dijkstra_lower(const EdgeGraph& graph, std::uint32_t source, std::span<float> bound, DijkstraWorkspace& work);

// Rows of geodesic distances from a list of source vertices, #sources x #V floats, raw
// (mesh units). Memory: 4 * #sources * #V bytes.
class GeodesicRows {
 public:
  GeodesicRows() = default;
  explicit GeodesicRows(std::size_t n_vertices) : n_vertices_(n_vertices) {}

  std::size_t n_vertices() const { return n_vertices_; }
  std::size_t n_rows() const { return sources_.size(); }
  std::uint32_t source(std::size_t r) const { return sources_[r]; }
  const std::vector<std::uint32_t>& sources() const { return sources_; }
  std::span<const float> row(std::size_t r) const {
    return {data_.data() + r * n_vertices_, n_vertices_};
  }
  std::span<float> mutable_row(std::size_t r) {
    return {data_.data() + r * n_vertices_, n_vertices_};
  }
  // Room for `rows` rows without reallocating (and copying) as rows are appended.
  void reserve(std::size_t rows) {
    sources_.reserve(rows);
    data_.reserve(rows * n_vertices_);
  }
  // Appends an uninitialised row for `source` and returns it for filling.
  std::span<float> append(std::uint32_t source);
  // Appends a copy of `distances` (#V entries) as the row of `source`.
  void append(std::uint32_t source, std::span<const float> distances);
  // Computes and appends the row of `source`.
  void compute(const EdgeGraph& graph, std::uint32_t source, DijkstraWorkspace& work);
  // Replaces row r with the row of a new source vertex.
  void recompute(std::size_t r, const EdgeGraph& graph, std::uint32_t source,
                 DijkstraWorkspace& work);
  // The same with the distances of `solver` (distance_solver.h).
  void compute(const EdgeGraph& graph, const DistanceSolver& solver, std::uint32_t source);
  void recompute(std::size_t r, const EdgeGraph& graph, const DistanceSolver& solver, std::uint32_t source);
  // Appends the rows of several sources, computed together (DistanceSolver's batch call, on up
  // to `threads` threads; the rows do not depend on it).
  void compute(const EdgeGraph& graph, const DistanceSolver& solver, std::span<const std::uint32_t> sources,
               unsigned threads = 1);
  // Replaces rows[k] with the row of sources[k] for each k, computed together (the same).
  void recompute(std::span<const std::size_t> rows, const EdgeGraph& graph, const DistanceSolver& solver,
                 std::span<const std::uint32_t> sources, unsigned threads = 1);
  // Keeps only the first k rows.
  void truncate(std::size_t k);
  std::size_t bytes() const { return data_.size() * sizeof(float); }

 private:
  std::size_t n_vertices_ = 0;
  std::vector<std::uint32_t> sources_;
  std::vector<float, BulkAllocator<float>> data_;  // huge pages, not zeroed (bulk_allocator.h)
};

// Number of farthest-point samples whose rows define the reference maximum geodesic distance.
// Fixed (as in ../shared/evaluator) so that the normaliser depends on the mesh alone, never on
// how many samples a job asked for.
inline constexpr std::size_t kReferenceSamples = 100;

// Reference maximum geodesic distance of the largest component (mesh units): the largest
// finite entry of `start_row` (the row of the FPS start probe) and of the first
// kReferenceSamples rows of `fps_rows`, improved by an iterated farthest-vertex sweep from the
// far end of the longest row (at most 10 extra Dijkstra runs). A lower bound of the true
// maximum that equals the independent evaluator's normaliser. O(10 (V + E) log V).
double reference_diameter(const EdgeGraph& graph, std::span<const float> start_row,
                          const GeodesicRows& fps_rows, DijkstraWorkspace& work,
                          const DistanceSolver* solver = nullptr);

}  // namespace isocorr
