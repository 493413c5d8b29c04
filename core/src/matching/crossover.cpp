#include "isocorr/matching/crossover.h"

#include <algorithm>

namespace isocorr {

std::vector<Substring> random_substrings(std::size_t n, Rng& rng) {
  std::vector<Substring> out;
  if (n == 0) return out;
  const auto size = static_cast<std::uint32_t>(n);
  const std::uint32_t x = n >= 3 ? rng.between(1, 3) : 1;
  const std::uint32_t max_len = std::max<std::uint32_t>(1, (size + 2 * x - 1) / (2 * x));
  // Rejection sampling against Eq. 4; bounded so a crowded chromosome cannot loop forever.
  for (int attempt = 0; attempt < 32 && out.size() < x; ++attempt) {
    const std::uint32_t len = rng.between(1, std::min(max_len, size));
    const std::uint32_t start = rng.below(size - len + 1);
    const Substring q{start, start + len - 1};
    const bool clash = std::any_of(out.begin(), out.end(),
                                   [&](const Substring& e) { return substrings_overlap(q, e); });
    if (!clash) out.push_back(q);
  }
  return out;
}

void crossover(std::span<const std::uint32_t> winner, std::span<const std::uint32_t> loser,
               std::span<const Substring> substrings, std::span<std::uint32_t> child,
               CrossoverScratch& s) {
  const std::size_t n = loser.size();
  std::copy(loser.begin(), loser.end(), child.begin());
  s.in_transfer.assign(n, 0);
  s.in_delete.assign(n, 0);
  s.position.resize(n);
  s.transfer.clear();
  s.remove.clear();
  s.marked.clear();
  for (std::size_t j = 0; j < n; ++j) s.position[loser[j]] = static_cast<std::uint32_t>(j);
  // T (transfer) and D (delete), in substring order.
  for (const Substring& sub : substrings) {
    for (std::uint32_t j = sub.start; j <= sub.end; ++j) {
      s.transfer.push_back(winner[j]);
      s.remove.push_back(loser[j]);
      s.in_transfer[winner[j]] = 1;
      s.in_delete[loser[j]] = 1;
    }
  }
  // M: positions (outside the substrings) that would hold a duplicate.
  for (std::uint32_t t : s.transfer) {
    if (!s.in_delete[t]) s.marked.push_back(s.position[t]);
  }
  // Each marked position takes the next deleted value that is not transferred.
  std::size_t m = 0;
  for (std::uint32_t d : s.remove) {
    if (!s.in_transfer[d]) child[s.marked[m++]] = d;
  }
  for (const Substring& sub : substrings) {
    for (std::uint32_t j = sub.start; j <= sub.end; ++j) child[j] = winner[j];
  }
}

}  // namespace isocorr
