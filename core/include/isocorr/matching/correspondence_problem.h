// The full sample correspondence as a permutation problem (paper Sec. 4.2-4.4): chromosome
// pi maps source sample i to target sample pi[i]; fitness 1 - D_iso with phi' = phi, the
// descriptor-guided initial chromosomes (Sec. 4.3) and the compatibility-swap mutation (Fig. 7).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "isocorr/matching/genetic_algorithm.h"
#include "isocorr/matching/initial_bijection.h"
#include "isocorr/sampling/sample_set.h"

namespace isocorr {

class CorrespondenceProblem final : public PermutationProblem {
 public:
  // phi: the initial bijection; tau: the descriptor compatibility threshold (normalised
  // geodesic units, paper: 0.125). Both sample sets must have the same size N.
  // O(N^2 |phi|) to build; keeps N^2 doubles and N^2 bytes.
  // extra_cost (optional, N x N row-major): added to every cost(i, j), e.g. the orientation
  // mismatch term of bijection_selection.h.
  CorrespondenceProblem(const SampleSet& source, const SampleSet& target,
                        std::vector<SamplePair> phi, double tau,
                        std::span<const double> extra_cost = {});

  std::size_t size() const override { return n_; }
  // 1 - (1/N) sum_i cost(i, pi[i]). O(N).
  double fitness(std::span<const std::uint32_t> chromosome) const override;
  // Sec. 4.3: phi's own matches first, then every other source sample (in random order)
  // takes a random still-free compatible target sample, or the first free one.
  void random_chromosome(std::span<std::uint32_t> chromosome, Rng& rng) const override;
  // Fig. 7: for i = 0..N-2 with an incompatible gene, swap in a random compatible gene from
  // the right (none: left as is). O(N + sum |candidates|).
  std::uint32_t mutate(std::span<std::uint32_t> chromosome, Rng& rng) const override;
  // Eq. 1-2 over the whole map (phi' = all other matches). O(N^2).
  double map_d_iso(std::span<const std::uint32_t> chromosome) const override;

  // d_iso of match (i, j) against phi only: mean_k |g_s[i][k] - g_t[j][k]| (Eq. 2 with
  // phi' = phi minus the match itself).
  double cost(std::uint32_t i, std::uint32_t j) const { return cost_[i * n_ + j]; }
  // Eq. 3: max_k |g_s[i][k] - g_t[j][k]| <= tau.
  bool compatible(std::uint32_t i, std::uint32_t j) const { return compatible_[i * n_ + j] != 0; }
  const std::vector<std::uint32_t>& candidates(std::uint32_t i) const { return candidates_[i]; }

 private:
  const SampleSet& source_;
  const SampleSet& target_;
  std::size_t n_;
  std::vector<SamplePair> phi_;
  std::vector<double> cost_;
  std::vector<std::uint8_t> compatible_;
  std::vector<std::vector<std::uint32_t>> candidates_;  // compatible targets per source sample
};

// Eq. 1-2 per match for a full map: d_iso[i] = mean over l != i of
// |D_s(i, l) - D_t(pi[i], pi[l])|. O(N^2).
std::vector<double> per_match_d_iso(const SampleSet& source, const SampleSet& target,
                                    std::span<const std::uint32_t> pi);

}  // namespace isocorr
