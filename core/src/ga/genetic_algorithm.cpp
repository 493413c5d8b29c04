#include "isocorr/ga/genetic_algorithm.h"

#include <algorithm>
#include <chrono>
#include <numeric>

#include "isocorr/ga/crossover.h"
#include "isocorr/util/parallel.h"

namespace isocorr {
namespace {

// Stream domains, so the draws of different steps never coincide.
constexpr std::uint64_t kInitDomain = 0x1417ULL;
constexpr std::uint64_t kCrossoverDomain = 0xc405ULL;
constexpr std::uint64_t kMutationDomain = 0x3070ULL;
// Chromosomes a thread takes at a time (parallel_for_dynamic): each slot draws from its own
// stream, so neither the blocks nor the threads change the result.
constexpr std::size_t kGrain = 16;

}  // namespace

const char* ga_stop_name(GaStop stop) {
  switch (stop) {
    case GaStop::kConverged: return "converged";
    case GaStop::kStalled: return "stalled";
    case GaStop::kNoSwaps: return "no_swaps";
    case GaStop::kMaxGenerations: return "max_generations";
  }
  return "unknown";
}

std::size_t population_size(const GaOptions& options, std::size_t genes) {
  if (options.population != 0) return options.population;
  const std::size_t paper = kChromosomesPerGene * std::min(genes, kPopulationGenes);
  return std::max<std::size_t>(4, std::min(paper, kPopulationGeneSlots / std::max<std::size_t>(genes, 1)));
}

Result<GaResult> run_genetic_algorithm(const PermutationProblem& problem, const GaOptions& options,
                                       std::uint64_t seed, unsigned threads, Phase phase, ProgressSink* progress,
                                       const CancelToken* cancel) {
  const std::size_t n = problem.size();
  if (n == 0) return invalid_argument("genetic algorithm needs at least one gene");
  const std::size_t pop = population_size(options, n);
  if (pop < 4) return invalid_argument("population must hold at least 4 chromosomes");
  const std::size_t good = pop / 2;
  const bool idempotent = problem.mutation_idempotent();
  const auto t0 = std::chrono::steady_clock::now();

  std::vector<std::uint32_t> genes(pop * n), sorted(pop * n);
  std::vector<double> fit(pop), sorted_fit(pop);
  auto chromosome = [&](std::size_t i) { return std::span<std::uint32_t>(genes.data() + i * n, n); };

  parallel_for_dynamic(pop, threads, kGrain, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      Rng rng(derive_seed(seed, kInitDomain, i));
      problem.random_chromosome(chromosome(i), rng);
      fit[i] = problem.fitness(chromosome(i));
    }
  });

  // settled[i]: chromosome i was mutated and has not changed since. When the problem's mutation
  // is idempotent (a second pass over its output makes no swap and draws nothing), such a
  // chromosome's mutation is skipped: the same chromosome, and every other slot draws from its
  // own stream.
  std::vector<std::uint8_t> settled(pop, 0), sorted_settled(pop);
  std::vector<std::uint32_t> order(pop);
  auto sort_population = [&] {
    std::iota(order.begin(), order.end(), 0u);
    std::stable_sort(order.begin(), order.end(),
                     [&](std::uint32_t a, std::uint32_t b) { return fit[a] > fit[b]; });
    for (std::size_t r = 0; r < pop; ++r) {
      std::copy_n(genes.data() + order[r] * n, n, sorted.data() + r * n);
      sorted_fit[r] = fit[order[r]];
      sorted_settled[r] = settled[order[r]];
    }
    genes.swap(sorted);
    fit.swap(sorted_fit);
    settled.swap(sorted_settled);
  };
  sort_population();

  GaResult result;
  std::vector<std::uint32_t> swaps(pop);
  std::uint32_t last_improvement = 0, last_swap = 0;
  double elite = fit[0];
  double elite_d_iso = problem.map_d_iso(chromosome(0));

  for (std::uint32_t gen = 1;; ++gen) {
    // Fig. 6: the convergence rules are checked on the current (sorted) population.
    if (fit[0] > 1.0 - options.epsilon) { result.stop = GaStop::kConverged; break; }
    if (gen - 1 - last_improvement >= options.stall_generations) { result.stop = GaStop::kStalled; break; }
    if (gen > options.no_swap_generations && gen - 1 - last_swap >= options.no_swap_generations) {
      result.stop = GaStop::kNoSwaps;
      break;
    }
    if (gen > options.max_generations) { result.stop = GaStop::kMaxGenerations; break; }
    if (cancel && cancel->stop_requested()) {
      return Error{cancel->cancelled() ? ErrorCode::kCancelled : ErrorCode::kDeadlineExceeded,
                   "genetic algorithm stopped at generation " + std::to_string(gen)};
    }

    // Crossover: bad-part slots are replaced by the best of several children of two random
    // good parents. Only the bad part is written, and parents are read from the good part.
    parallel_for_dynamic(pop - good, threads, kGrain, [&](std::size_t b, std::size_t e) {
      CrossoverScratch scratch;
      std::vector<std::uint32_t> child(n), best_child(n);
      for (std::size_t k = b; k < e; ++k) {
        const std::size_t slot = good + k;
        Rng rng(derive_seed(seed, kCrossoverDomain + (std::uint64_t{gen} << 20), slot));
        if (rng.uniform() >= options.crossover_rate) continue;
        std::uint32_t p = rng.below(static_cast<std::uint32_t>(good));
        std::uint32_t q = rng.below(static_cast<std::uint32_t>(good - 1));
        if (q >= p) ++q;
        const std::uint32_t winner = std::min(p, q), loser = std::max(p, q);  // sorted: lower is fitter
        double best = -std::numeric_limits<double>::infinity();
        index_loser(chromosome(loser), scratch);  // the children share their parents
        for (std::uint32_t c = 0; c < std::max(1u, options.children_per_crossover); ++c) {
          const auto subs = random_substrings(n, rng);
          crossover_indexed(chromosome(winner), chromosome(loser), subs, child, scratch);
          const double f = problem.fitness(child);
          if (f > best) {
            best = f;
            best_child.swap(child);
          }
        }
        std::copy(best_child.begin(), best_child.end(), chromosome(slot).begin());
        fit[slot] = best;
        settled[slot] = 0;
      }
    });

    // Mutation of everyone but the elite (index 0): the children in the bad part need far more
    // swaps than the good part, hence blocks claimed by whichever thread is free.
    parallel_for_dynamic(pop - 1, threads, kGrain, [&](std::size_t b, std::size_t e) {
      for (std::size_t k = b; k < e; ++k) {
        const std::size_t slot = 1 + k;
        Rng rng(derive_seed(seed, kMutationDomain + (std::uint64_t{gen} << 20), slot));
        swaps[slot] = 0;
        if (rng.uniform() >= options.mutation_rate || settled[slot]) continue;
        settled[slot] = idempotent ? 1 : 0;
        swaps[slot] = problem.mutate(chromosome(slot), rng);
        if (swaps[slot]) fit[slot] = problem.fitness(chromosome(slot));
      }
    });
    std::uint64_t total_swaps = 0;
    for (std::size_t i = 1; i < pop; ++i) total_swaps += swaps[i];

    sort_population();
    result.generations = gen;
    if (fit[0] > elite) {
      elite = fit[0];
      last_improvement = gen;
      elite_d_iso = problem.map_d_iso(chromosome(0));
    }
    if (total_swaps) last_swap = gen;
    result.best_fitness_history.push_back(fit[0]);
    if (progress) {
      GenerationStats stats;
      stats.generation = gen;
      stats.best_fitness = fit[0];
      stats.mean_fitness = std::accumulate(fit.begin(), fit.end(), 0.0) / static_cast<double>(pop);
      stats.best_d_iso = elite_d_iso;
      stats.swaps = total_swaps;
      stats.elapsed_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      progress->generation(phase, stats);
    }
  }
  result.best.assign(genes.begin(), genes.begin() + static_cast<std::ptrdiff_t>(n));
  result.best_fitness = fit[0];
  return result;
}

}  // namespace isocorr
