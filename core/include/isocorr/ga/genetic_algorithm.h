// The evolution loop of the paper (Sec. 4.4, Fig. 6): a population of permutations, sorted by
// fitness, whose bad half is partly replaced by crossovers of two good parents (best of five
// children) and which is then mutated, the elite excepted (elitism for free). Problem-specific
// parts (fitness, mutation, initial chromosomes) come from a PermutationProblem, so the same
// loop finds the initial bijection of extremities and the full correspondence.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "isocorr/util/progress.h"
#include "isocorr/util/random.h"
#include "isocorr/util/status.h"

namespace isocorr {

class PermutationProblem {
 public:
  virtual ~PermutationProblem() = default;
  // Genes per chromosome (a chromosome is a permutation of 0..size()-1).
  virtual std::size_t size() const = 0;
  // Fitness in (-inf, 1]; higher is better. Must be safe to call from several threads.
  virtual double fitness(std::span<const std::uint32_t> chromosome) const = 0;
  // Fills a chromosome of the initial population.
  virtual void random_chromosome(std::span<std::uint32_t> chromosome, Rng& rng) const = 0;
  // Mutates in place; returns the number of gene swaps made.
  virtual std::uint32_t mutate(std::span<std::uint32_t> chromosome, Rng& rng) const = 0;
  // True when mutate is idempotent: on a chromosome mutate itself returned it changes nothing
  // and draws nothing from `rng` (the GA then skips such chromosomes' mutations).
  virtual bool mutation_idempotent() const { return false; }
  // D_iso of the map a chromosome stands for, reported in progress events.
  virtual double map_d_iso(std::span<const std::uint32_t> chromosome) const {
    return 1.0 - fitness(chromosome);
  }
};

struct GaOptions {
  std::size_t population = 0;          // P; 0: population_size's rule (the paper's 10 N)
  double crossover_rate = 0.85;        // f_crossover (paper)
  double mutation_rate = 0.85;         // f_mutation (paper)
  std::uint32_t children_per_crossover = 5;  // best of five children (paper)
  std::uint32_t max_generations = 1000;
  std::uint32_t stall_generations = 100;     // L1: stop when the elite is fixed this long
  std::uint32_t no_swap_generations = 10;    // L2: stop after this many swap-free generations
  double epsilon = 0.001;                    // stop when elite fitness > 1 - epsilon
};

// The paper's population: 10 chromosomes per gene (Sec. 4.4), up to kPopulationGenes genes:
// beyond, the population stays 10 x kPopulationGenes, so that a generation costs O(P N), not
// O(N^2) (the stages after the GA decide the final map; docs/algorithm.md); and beyond
// kPopulationGeneSlots / (10 kPopulationGenes) = 250 genes it shrinks so that P N stays
// kPopulationGeneSlots (1000 at N = 500, 500 at N = 1000): a generation's cost stops growing.
inline constexpr std::size_t kChromosomesPerGene = 10;
inline constexpr std::size_t kPopulationGenes = 200;
inline constexpr std::size_t kPopulationGeneSlots = 500000;
// P as a run uses it: options.population when set, else min(kChromosomesPerGene x min(`genes`,
// kPopulationGenes), kPopulationGeneSlots / `genes`), at least 4. O(1).
std::size_t population_size(const GaOptions& options, std::size_t genes);

enum class GaStop { kConverged, kStalled, kNoSwaps, kMaxGenerations };
const char* ga_stop_name(GaStop stop);

struct GaResult {
  std::vector<std::uint32_t> best;   // the elite chromosome
  double best_fitness = 0;
  std::uint32_t generations = 0;     // generations evolved
  GaStop stop = GaStop::kMaxGenerations;
  std::vector<double> best_fitness_history;  // elite fitness after each generation (monotone)
};

// Runs the loop until a Fig. 6 rule stops it. Each chromosome slot of each generation draws
// from its own stream derived from `seed`, so the result does not depend on `threads` (0: one
// per hardware thread). Fails with kInvalidArgument (size 0, population < 4) or
// kCancelled/kDeadlineExceeded. O(G P N) time (G generations) plus the problem's costs; O(P N)
// memory.
Result<GaResult> run_genetic_algorithm(const PermutationProblem& problem, const GaOptions& options,
                                       std::uint64_t seed, unsigned threads, Phase phase, ProgressSink* progress,
                                       const CancelToken* cancel);

}  // namespace isocorr
