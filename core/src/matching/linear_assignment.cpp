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
  for (std::size_t i = 1; i <= n; ++i) {
    match[0] = i;
    std::size_t j0 = 0;
    std::fill(min_to.begin(), min_to.end(), inf);
    std::fill(used.begin(), used.end(), 0);
    do {
      used[j0] = 1;
      const std::size_t i0 = match[j0];
      double delta = inf;
      std::size_t j1 = 0;
      for (std::size_t j = 1; j <= m; ++j) {
        if (used[j]) continue;
        const double reduced = cost[(i0 - 1) * m + (j - 1)] - u[i0] - v[j];
        if (reduced < min_to[j]) {
          min_to[j] = reduced;
          way[j] = j0;
        }
        if (min_to[j] < delta) {
          delta = min_to[j];
          j1 = j;
        }
      }
      for (std::size_t j = 0; j <= m; ++j) {
        if (used[j]) {
          u[match[j]] += delta;
          v[j] -= delta;
        } else {
          min_to[j] -= delta;
        }
      }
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
