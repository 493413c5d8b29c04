// Disjoint sets of the ids 0..n-1 (union-find with path halving), each set named by its least
// id: the connected groups of a mesh's vertices (mesh_report.h, vertex_clustering.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <numeric>
#include <vector>

namespace isocorr {

class DisjointSets {
 public:
  // n singletons. O(n).
  explicit DisjointSets(std::size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0u); }

  // The least id of v's set. Amortised almost O(1) (paths are halved as they are walked).
  std::uint32_t root(std::uint32_t v) {
    while (parent_[v] != v) {
      parent_[v] = parent_[parent_[v]];
      v = parent_[v];
    }
    return v;
  }

  // Merges the sets of a and b (the larger root is attached to the smaller). Amortised almost O(1).
  void join(std::uint32_t a, std::uint32_t b) {
    const std::uint32_t ra = root(a), rb = root(b);
    if (ra != rb) parent_[ra < rb ? rb : ra] = ra < rb ? ra : rb;
  }

 private:
  std::vector<std::uint32_t> parent_;
};

}  // namespace isocorr
