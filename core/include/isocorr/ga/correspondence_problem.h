// The full sample correspondence as a permutation problem (paper Sec. 4.2-4.4): chromosome
// pi maps source sample i to target sample pi[i]; fitness 1 - D_iso with phi' = phi, the
// descriptor-guided initial chromosomes (Sec. 4.3) and the compatibility-swap mutation (Fig. 7).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "isocorr/ga/genetic_algorithm.h"
#include "isocorr/ga/initial_bijection.h"
#include "isocorr/sampling/sample_set.h"

namespace isocorr {

class CorrespondenceProblem final : public PermutationProblem {
 public:
  // phi: the initial bijection; tau: the descriptor compatibility threshold (normalised
  // geodesic units, paper: 0.125). The target may have more samples, M >= N (a part onto its
  // whole, paper Sec. 7.5.2): a chromosome is then a permutation of M whose first N genes are
  // the matches and the other M - N the dummy entries of the whole's unmatched samples.
  // O(N M |phi|) to build; keeps N M doubles and N M bits.
  // extra_cost (optional, N x M row-major): added to every cost(i, j), e.g. the orientation
  // mismatch term of bijection_selection.h.
  CorrespondenceProblem(const SampleSet& source, const SampleSet& target,
                        std::vector<SamplePair> phi, double tau,
                        std::span<const double> extra_cost = {});

  std::size_t size() const override { return m_; }
  std::size_t matches() const { return n_; }  // N: the genes that are matches
  // 1 - (1/N) sum_{i < N} cost(i, pi[i]). O(N).
  double fitness(std::span<const std::uint32_t> chromosome) const override;
  // Sec. 4.3: phi's own matches first, then every other source sample (in random order)
  // takes a random still-free compatible target sample, or the first free one; the dummy
  // genes take the target samples left, in random order. O(N M / 64).
  void random_chromosome(std::span<std::uint32_t> chromosome, Rng& rng) const override;
  // Fig. 7: for each match i (i < N, and i < M - 1) with an incompatible gene, swap in a random
  // compatible gene from the right, dummies included (none: left as is). O(M + (incompatible
  // genes) M / 64).
  std::uint32_t mutate(std::span<std::uint32_t> chromosome, Rng& rng) const override;
  // True: after a pass, every match gene is compatible or has no compatible gene to its right,
  // and both depend only on the genes left of it, which a pass never changes again.
  bool mutation_idempotent() const override { return true; }
  // Eq. 1-2 over the whole map (phi' = all other matches; the first N genes). O(N^2).
  double map_d_iso(std::span<const std::uint32_t> chromosome) const override;

  // d_iso of match (i, j) against phi only: mean_k |g_s[i][k] - g_t[j][k]| (Eq. 2 with
  // phi' = phi minus the match itself).
  double cost(std::uint32_t i, std::uint32_t j) const { return cost_[i * m_ + j]; }
  // Eq. 3: max_k |g_s[i][k] - g_t[j][k]| <= tau. O(1).
  bool compatible(std::uint32_t i, std::uint32_t j) const;

 private:
  const SampleSet& source_;
  const SampleSet& target_;
  std::size_t n_, m_;
  std::size_t words_;  // 64-bit words per row of compatible_
  std::vector<SamplePair> phi_;
  std::vector<double> cost_;
  std::vector<std::uint64_t> compatible_;  // N rows of M bits: bit j of row i is compatible(i, j)
};

// Eq. 1-2 per match for a full map: d_iso[i] = mean over l != i of
// |D_s(i, l) - D_t(pi[i], pi[l])|. O(N^2).
std::vector<double> per_match_d_iso(const SampleSet& source, const SampleSet& target,
                                    std::span<const std::uint32_t> pi);

}  // namespace isocorr
