#include "isocorr/ga/correspondence_problem.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <numeric>

namespace isocorr {

namespace {

// Bit j of a row of 64-bit words.
bool bit(const std::uint64_t* row, std::uint32_t j) { return (row[j >> 6] >> (j & 63)) & 1; }
void set_bit(std::uint64_t* row, std::uint32_t j) { row[j >> 6] |= std::uint64_t{1} << (j & 63); }

// Bits set in x, inline: the baseline x86-64 build has no popcnt instruction, and libgcc's
// __popcountdi2 is a call per word.
inline std::uint32_t ones(std::uint64_t x) {
  x = x - ((x >> 1) & 0x5555555555555555ULL);
  x = (x & 0x3333333333333333ULL) + ((x >> 2) & 0x3333333333333333ULL);
  x = (x + (x >> 4)) & 0x0f0f0f0f0f0f0f0fULL;
  return static_cast<std::uint32_t>((x * 0x0101010101010101ULL) >> 56);
}

// The set bits of `allowed & ~taken` (rows of `words` words): how many, and the k-th (k <
// count) in ascending order. The candidate scans of the initial chromosomes and the mutation
// are these: a word op per 64 targets instead of a look-up per compatible target.
std::uint32_t count_free(const std::uint64_t* allowed, const std::uint64_t* taken, std::size_t words) {
  std::uint32_t count = 0;
  for (std::size_t w = 0; w < words; ++w) count += ones(allowed[w] & ~taken[w]);
  return count;
}
std::uint32_t nth_free(const std::uint64_t* allowed, const std::uint64_t* taken, std::size_t words, std::uint32_t k) {
  for (std::size_t w = 0; w < words; ++w) {
    std::uint64_t x = allowed[w] & ~taken[w];
    const std::uint32_t here = ones(x);
    if (k >= here) {
      k -= here;
      continue;
    }
    for (; k > 0; --k) x &= x - 1;  // drop the k lowest set bits
    return static_cast<std::uint32_t>(w * 64 + static_cast<std::size_t>(std::countr_zero(x)));
  }
  return 0;  // not reached: k < count_free
}

// Fig. 7's mutation (CorrespondenceProblem::mutate) over raw rows, with `Ones` counting the
// bits of a word. Compiled for the baseline and with the popcnt instruction (mutate_popcnt,
// picked at run time as the other kernels): a count is a count, so both make the same swaps.
struct SoftOnes {
  static std::uint32_t of(std::uint64_t x) { return ones(x); }
};
struct HardOnes {
  [[gnu::always_inline]] static std::uint32_t of(std::uint64_t x) { return static_cast<std::uint32_t>(__builtin_popcountll(x)); }
};
template <typename Ones>
[[gnu::always_inline]] inline std::uint32_t mutate_rows(std::span<std::uint32_t> c, Rng& rng, const std::uint64_t* compatible,
                                                        std::size_t words, std::size_t n, std::size_t m) {
  // The genes right of i are the targets not in c[0..i] (a permutation), and c[i] itself is
  // not compatible when a swap is drawn: the compatible genes to the right are the compatible
  // targets not in c[0..i-1] (`left`, built as i advances; positions left of i never change
  // again). position[v]: where target v sits, kept up to date across swaps.
  // Per-thread scratch: the GA mutates every chromosome of every generation.
  thread_local std::vector<std::uint32_t> position;
  thread_local std::vector<std::uint64_t> left;
  position.resize(m);
  left.assign(words, 0);
  for (std::uint32_t i = 0; i < m; ++i) position[c[i]] = i;
  std::uint32_t swaps = 0;
  for (std::uint32_t i = 0; i < n && i + 1 < m; ++i) {
    const std::uint64_t* allowed = compatible + i * words;
    if (!bit(allowed, c[i])) {
      // Uniform among them, in ascending target order (the draw a list of them would make).
      std::uint32_t count = 0;
      for (std::size_t w = 0; w < words; ++w) count += Ones::of(allowed[w] & ~left[w]);
      if (count > 0) {
        std::uint32_t k = rng.below(count), v = 0;
        for (std::size_t w = 0; w < words; ++w) {
          std::uint64_t x = allowed[w] & ~left[w];
          const std::uint32_t here = Ones::of(x);
          if (k >= here) {
            k -= here;
            continue;
          }
          for (; k > 0; --k) x &= x - 1;  // drop the k lowest set bits
          v = static_cast<std::uint32_t>(w * 64 + static_cast<std::size_t>(std::countr_zero(x)));
          break;
        }
        const std::uint32_t j = position[v];
        std::swap(c[i], c[j]);
        position[c[i]] = i;
        position[c[j]] = j;
        ++swaps;
      }
    }
    set_bit(left.data(), c[i]);
  }
  return swaps;
}
using MutateRows = std::uint32_t (*)(std::span<std::uint32_t>, Rng&, const std::uint64_t*, std::size_t, std::size_t,
                                     std::size_t);
std::uint32_t mutate_baseline(std::span<std::uint32_t> c, Rng& rng, const std::uint64_t* compatible, std::size_t words,
                              std::size_t n, std::size_t m) {
  return mutate_rows<SoftOnes>(c, rng, compatible, words, n, m);
}
__attribute__((target("popcnt"))) std::uint32_t mutate_popcnt(std::span<std::uint32_t> c, Rng& rng,
                                                              const std::uint64_t* compatible, std::size_t words,
                                                              std::size_t n, std::size_t m) {
  return mutate_rows<HardOnes>(c, rng, compatible, words, n, m);
}
MutateRows mutate_for_cpu() { return __builtin_cpu_supports("popcnt") ? mutate_popcnt : mutate_baseline; }

}  // namespace

CorrespondenceProblem::CorrespondenceProblem(const SampleSet& source, const SampleSet& target,
                                             std::vector<SamplePair> phi, double tau,
                                             std::span<const double> extra_cost)
    : source_(source), target_(target), n_(source.size()), m_(std::max(source.size(), target.size())),
      words_((m_ + 63) / 64), phi_(std::move(phi)) {
  const std::size_t k = phi_.size();
  cost_.assign(n_ * m_, 0.0);
  compatible_.assign(n_ * words_, 0);
  std::vector<double> gs(k), gt(k);
  for (std::uint32_t i = 0; i < n_; ++i) {
    for (std::size_t q = 0; q < k; ++q) gs[q] = source.distance(phi_[q].source, i);
    for (std::uint32_t j = 0; j < m_; ++j) {
      double sum = 0, worst = 0;
      std::size_t terms = 0;
      for (std::size_t q = 0; q < k; ++q) {
        const double diff = std::abs(gs[q] - target.distance(phi_[q].target, j));
        worst = std::max(worst, diff);
        // phi' = phi minus the match itself (Eq. 2).
        if (phi_[q].source == i && phi_[q].target == j) continue;
        sum += diff;
        ++terms;
      }
      cost_[i * m_ + j] = (terms ? sum / static_cast<double>(terms) : 0.0) +
                          (extra_cost.empty() ? 0.0 : extra_cost[i * m_ + j]);
      if (worst <= tau) set_bit(compatible_.data() + i * words_, j);
    }
  }
}

bool CorrespondenceProblem::compatible(std::uint32_t i, std::uint32_t j) const {
  return bit(compatible_.data() + i * words_, j);
}

double CorrespondenceProblem::fitness(std::span<const std::uint32_t> c) const {
  double sum = 0;
  for (std::size_t i = 0; i < n_; ++i) sum += cost_[i * m_ + c[i]];
  return 1.0 - sum / static_cast<double>(n_);
}

void CorrespondenceProblem::random_chromosome(std::span<std::uint32_t> c, Rng& rng) const {
  std::vector<std::uint8_t> taken_source(n_, 0);
  std::vector<std::uint64_t> taken(words_, 0);  // target samples already given out
  for (const SamplePair& p : phi_) {
    if (taken_source[p.source] || bit(taken.data(), p.target)) continue;
    c[p.source] = p.target;
    taken_source[p.source] = 1;
    set_bit(taken.data(), p.target);
  }
  std::vector<std::uint32_t> order;
  for (std::uint32_t i = 0; i < n_; ++i) {
    if (!taken_source[i]) order.push_back(i);
  }
  for (std::size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng.below(static_cast<std::uint32_t>(i))]);
  std::uint32_t first_free = 0;
  for (std::uint32_t i : order) {
    // A uniform draw among the free compatible targets, ascending (as a list of them would be).
    const std::uint64_t* allowed = compatible_.data() + i * words_;
    const std::uint32_t free = count_free(allowed, taken.data(), words_);
    std::uint32_t pick;
    if (free > 0) {
      pick = nth_free(allowed, taken.data(), words_, rng.below(free));
    } else {
      while (bit(taken.data(), first_free)) ++first_free;
      pick = first_free;
    }
    c[i] = pick;
    set_bit(taken.data(), pick);
  }
  if (m_ == n_) return;
  std::vector<std::uint32_t> rest;
  for (std::uint32_t j = 0; j < m_; ++j) {
    if (!bit(taken.data(), j)) rest.push_back(j);
  }
  for (std::size_t i = rest.size(); i > 1; --i) std::swap(rest[i - 1], rest[rng.below(static_cast<std::uint32_t>(i))]);
  std::copy(rest.begin(), rest.end(), c.begin() + static_cast<std::ptrdiff_t>(n_));
}

std::uint32_t CorrespondenceProblem::mutate(std::span<std::uint32_t> c, Rng& rng) const {
  static const MutateRows mutate_rows_for_cpu = mutate_for_cpu();
  return mutate_rows_for_cpu(c, rng, compatible_.data(), words_, n_, m_);
}

double CorrespondenceProblem::map_d_iso(std::span<const std::uint32_t> c) const {
  const auto d = per_match_d_iso(source_, target_, c.first(n_));
  return d.empty() ? 0.0 : std::accumulate(d.begin(), d.end(), 0.0) / static_cast<double>(d.size());
}

std::vector<double> per_match_d_iso(const SampleSet& source, const SampleSet& target,
                                    std::span<const std::uint32_t> pi) {
  const std::size_t n = pi.size();
  std::vector<double> out(n, 0.0);
  if (n < 2) return out;
  for (std::size_t i = 0; i < n; ++i) {
    const auto rs = source.row(i);
    const auto rt = target.row(pi[i]);
    double sum = 0;
    for (std::size_t l = 0; l < n; ++l) sum += std::abs(static_cast<double>(rs[l]) - rt[pi[l]]);
    out[i] = sum / static_cast<double>(n - 1);
  }
  return out;
}

}  // namespace isocorr
