#include "isocorr/matching/linear_assignment.h"

#include <limits>

namespace isocorr {

std::vector<std::uint32_t> linear_assignment(std::span<const double> cost, std::size_t n) {
  return linear_assignment(cost, n, n);
}

std::vector<std::uint32_t> linear_assignment(std::span<const double> cost, std::size_t n, std::size_t m) {
  // 1-based potentials u (rows), v (columns); match[j] = row matched to column j (0: none).
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> u(n + 1, 0.0), v(m + 1, 0.0), min_to(m + 1);
  std::vector<std::size_t> match(m + 1, 0), way(m + 1, 0);
  std::vector<char> used(m + 1);
  std::vector<std::size_t> used_columns;  // the columns with used[j], in the order they were used
  used_columns.reserve(m + 1);
  for (std::size_t i = 1; i <= n; ++i) {
    match[0] = i;
    std::size_t j0 = 0;
    std::fill(min_to.begin(), min_to.end(), inf);
    std::fill(used.begin(), used.end(), 0);
    used_columns.clear();
    do {
      used[j0] = 1;
      used_columns.push_back(j0);
      const std::size_t i0 = match[j0];
      const double ui = u[i0];
      const double* row = cost.data() + (i0 - 1) * m - 1;  // row[j], j = 1..m
      double delta = inf;
      std::size_t j1 = 0;
      // Selects instead of branches (which columns improve is as good as random); the same
      // values as the textbook loop.
      for (std::size_t j = 1; j <= m; ++j) {
        const bool open = !used[j];
        const double reduced = row[j] - ui - v[j];
        const bool better = open && reduced < min_to[j];
        min_to[j] = better ? reduced : min_to[j];
        way[j] = better ? j0 : way[j];
        const bool lowest = open && min_to[j] < delta;
        delta = lowest ? min_to[j] : delta;
        j1 = lowest ? j : j1;
      }
      // Used columns (each matched to its own row) move their potentials; the others' slack
      // falls by delta (x - 0 is x exactly for the used ones).
      for (const std::size_t j : used_columns) {
        u[match[j]] += delta;
        v[j] -= delta;
      }
      for (std::size_t j = 0; j <= m; ++j) min_to[j] -= used[j] ? 0.0 : delta;
      j0 = j1;
    } while (match[j0] != 0);
    do {
      const std::size_t j1 = way[j0];
      match[j0] = match[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  std::vector<std::uint32_t> assignment(n);
  for (std::size_t j = 1; j <= m; ++j) {
    if (match[j] != 0) assignment[match[j] - 1] = static_cast<std::uint32_t>(j - 1);
  }
  return assignment;
}

}  // namespace isocorr
