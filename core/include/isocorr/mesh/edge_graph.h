// The edge graph of a triangle mesh: vertices joined by the (unique, undirected) edges of its
// faces, weighted by Euclidean edge length. Geodesics in core are shortest paths in this graph
// (Dijkstra along edges, as in the paper).
#pragma once

#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "isocorr/mesh/mesh.h"

namespace isocorr {

class EdgeGraph {
 public:
  struct Neighbor {
    std::uint32_t vertex;
    float length;  // Euclidean edge length, in mesh units (>= 0); 8-byte entries keep
                   // Dijkstra's inner loop in cache
  };

  // Builds the graph and its per-edge face counts. O(F log F) time, O(V + E) memory (twice the
  // adjacency when it keeps a search order).
  // Precondition: check_mesh(mesh) passed.
  static EdgeGraph build(const TriangleMesh& mesh);

  std::size_t n_vertices() const { return offsets_.size() - 1; }
  std::size_t n_edges() const { return adjacency_.size() / 2; }
  std::span<const Neighbor> neighbors(std::uint32_t v) const {
    return {adjacency_.data() + offsets_[v], adjacency_.data() + offsets_[v + 1]};
  }

  // Connected components: label per vertex (0 = the largest component, then by size,
  // ties by lowest vertex id), count, and size of each.
  const std::vector<std::uint32_t>& component_labels() const { return component_; }
  std::size_t n_components() const { return component_sizes_.size(); }
  std::size_t component_size(std::uint32_t label) const { return component_sizes_[label]; }
  bool in_largest_component(std::uint32_t v) const { return component_[v] == 0; }

  // Edges with exactly one incident face (hole boundaries) and with three or more.
  std::size_t n_boundary_edges() const { return boundary_edges_.size(); }
  // The boundary edges themselves, (low id, high id), ascending.
  const std::vector<std::pair<std::uint32_t, std::uint32_t>>& boundary_edges() const { return boundary_edges_; }
  std::size_t n_nonmanifold_edges() const { return nonmanifold_edges_; }

  // A second copy of the adjacency in breadth-first order, kept only when the mesh's own
  // numbering scatters neighbours across memory (most edges join ids more than kFarIds apart,
  // as in a shuffled scan): dijkstra() then searches in that order, where neighbours sit close
  // together. Rank r is the r-th vertex of the breadth-first traversal; search_neighbors(r)
  // lists ranks. Empty (has_search_order() false) for meshes numbered with locality.
  static constexpr std::uint32_t kFarIds = 4096;
  bool has_search_order() const { return !search_vertex_.empty(); }
  std::uint32_t search_rank(std::uint32_t v) const { return search_rank_[v]; }
  std::uint32_t search_vertex(std::uint32_t r) const { return search_vertex_[r]; }
  std::span<const Neighbor> search_neighbors(std::uint32_t r) const {
    return {search_adjacency_.data() + search_offsets_[r], search_adjacency_.data() + search_offsets_[r + 1]};
  }

  // Dijkstra's bucket queue (geodesics.h): keys fall into buckets of this width (mesh units;
  // an eighth of the mean edge length), and at most dijkstra_buckets() of them are ever
  // occupied at once (longest edge / width + 2, rounded up to a power of two so that a
  // bucket's slot is a mask, not a division, away from its key). 0 buckets: a width cannot be used (no edge
  // of positive length, or an edge so long that the buckets would not pay); Dijkstra then
  // uses its heap.
  float dijkstra_bucket_width() const { return bucket_width_; }
  std::size_t dijkstra_buckets() const { return buckets_; }

 private:
  std::vector<std::size_t> offsets_;  // #V + 1
  std::vector<Neighbor> adjacency_;   // 2 #E entries
  std::vector<std::uint32_t> component_;
  std::vector<std::size_t> component_sizes_;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> boundary_edges_;
  std::size_t nonmanifold_edges_ = 0;
  std::vector<std::uint32_t> search_rank_, search_vertex_;
  std::vector<std::size_t> search_offsets_;
  std::vector<Neighbor> search_adjacency_;
  float bucket_width_ = 0;
  std::size_t buckets_ = 0;
};

// Summary of a mesh for people and results: counts, components, holes, degenerate faces,
// and one warning sentence per deliberate decision (e.g. "matching uses the largest of 3
// components"); mesh_report.h says the same from the faces alone. O(V + F).
MeshReport analyze_mesh(const TriangleMesh& mesh, const EdgeGraph& graph);

}  // namespace isocorr
