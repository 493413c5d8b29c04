#include "isocorr/ga/genetic_algorithm.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>

#include "isocorr/ga/correspondence_problem.h"
#include "isocorr/sampling/shape_preparation.h"
#include "test_pairs.h"

namespace isocorr {
namespace {

bool is_permutation_of_n(std::span<const std::uint32_t> c) {
  std::vector<std::uint32_t> s(c.begin(), c.end());
  std::sort(s.begin(), s.end());
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] != i) return false;
  }
  return true;
}

// Sample sets of two poses of the creature and their initial bijection, built once.
struct Fixture {
  PreparedShape source, target;
  InitialBijection phi;
  static const Fixture& get() {
    static const Fixture f = [] {
      auto pair = testing::posed_creatures(3, 0.0, 0.8);
      Fixture x{*prepare_shape(pair.source, 60), *prepare_shape(pair.target, 60), {}};
      x.phi = *find_initial_bijection(x.source.samples, x.target.samples, {}, 5, nullptr, nullptr);
      return x;
    }();
    return f;
  }
};

TEST(Mutation, KeepsAPermutationAndFixesIncompatibleGenes) {
  const Fixture& f = Fixture::get();
  CorrespondenceProblem problem(f.source.samples, f.target.samples, f.phi.pairs, 0.125);
  const std::size_t n = problem.size();
  for (std::uint64_t seed = 0; seed < 200; ++seed) {
    Rng rng(seed);
    std::vector<std::uint32_t> c(n);
    std::iota(c.begin(), c.end(), 0u);
    std::shuffle(c.begin(), c.end(), rng);
    std::size_t incompatible_before = 0, incompatible_after = 0;
    for (std::uint32_t i = 0; i < n; ++i) incompatible_before += !problem.compatible(i, c[i]);
    problem.mutate(c, rng);
    ASSERT_TRUE(is_permutation_of_n(c));
    for (std::uint32_t i = 0; i < n; ++i) incompatible_after += !problem.compatible(i, c[i]);
    EXPECT_LE(incompatible_after, incompatible_before);
  }
}

// The GA skips the mutation of a chromosome it mutated before and has not changed since: that
// is right only if a second pass changes nothing and draws nothing.
TEST(Mutation, IsIdempotent) {
  const Fixture& f = Fixture::get();
  CorrespondenceProblem problem(f.source.samples, f.target.samples, f.phi.pairs, 0.125);
  ASSERT_TRUE(problem.mutation_idempotent());
  const std::size_t n = problem.size();
  std::uint32_t swapped = 0;
  for (std::uint64_t seed = 0; seed < 200; ++seed) {
    Rng rng(seed);
    std::vector<std::uint32_t> c(n);
    std::iota(c.begin(), c.end(), 0u);
    std::shuffle(c.begin(), c.end(), rng);
    swapped += problem.mutate(c, rng);
    const std::vector<std::uint32_t> once = c;
    Rng again(seed + 1000), untouched(seed + 1000);
    EXPECT_EQ(problem.mutate(c, again), 0u);
    EXPECT_EQ(c, once);
    EXPECT_EQ(again(), untouched());  // nothing drawn
  }
  EXPECT_GT(swapped, 0u);  // the first passes did mutate
}

TEST(InitialPopulation, ChromosomesArePermutationsThatHonourPhi) {
  const Fixture& f = Fixture::get();
  CorrespondenceProblem problem(f.source.samples, f.target.samples, f.phi.pairs, 0.125);
  for (std::uint64_t seed = 0; seed < 50; ++seed) {
    Rng rng(seed);
    std::vector<std::uint32_t> c(problem.size());
    problem.random_chromosome(c, rng);
    ASSERT_TRUE(is_permutation_of_n(c));
    for (const SamplePair& p : f.phi.pairs) EXPECT_EQ(c[p.source], p.target);
  }
}

TEST(GeneticAlgorithm, EliteFitnessNeverDecreases) {
  const Fixture& f = Fixture::get();
  CorrespondenceProblem problem(f.source.samples, f.target.samples, f.phi.pairs, 0.125);
  GaOptions options;
  options.max_generations = 150;
  auto r = run_genetic_algorithm(problem, options, 42, 0, Phase::kGeneticAlgorithm, nullptr, nullptr);
  ASSERT_TRUE(r);
  ASSERT_FALSE(r->best_fitness_history.empty());
  for (std::size_t g = 1; g < r->best_fitness_history.size(); ++g) {
    EXPECT_GE(r->best_fitness_history[g], r->best_fitness_history[g - 1]);
  }
  EXPECT_TRUE(is_permutation_of_n(r->best));
  EXPECT_DOUBLE_EQ(problem.fitness(r->best), r->best_fitness);
}

TEST(GeneticAlgorithm, SameSeedSameResultForAnyThreadCount) {
  const Fixture& f = Fixture::get();
  CorrespondenceProblem problem(f.source.samples, f.target.samples, f.phi.pairs, 0.125);
  GaOptions options;
  options.max_generations = 60;
  auto a = run_genetic_algorithm(problem, options, 7, 1, Phase::kGeneticAlgorithm, nullptr, nullptr);
  auto b = run_genetic_algorithm(problem, options, 7, 2, Phase::kGeneticAlgorithm, nullptr, nullptr);
  auto c = run_genetic_algorithm(problem, options, 7, 5, Phase::kGeneticAlgorithm, nullptr, nullptr);
  ASSERT_TRUE(a && b && c);
  EXPECT_EQ(a->best, b->best);
  EXPECT_EQ(a->best, c->best);
  EXPECT_EQ(a->best_fitness_history, b->best_fitness_history);
  EXPECT_EQ(a->generations, c->generations);
}

TEST(GeneticAlgorithm, ProgressIsReportedPerGenerationAndCancelStopsIt) {
  const Fixture& f = Fixture::get();
  CorrespondenceProblem problem(f.source.samples, f.target.samples, f.phi.pairs, 0.125);
  struct Sink : ProgressSink {
    std::vector<std::uint32_t> seen;
    CancelToken* cancel = nullptr;
    void generation(Phase, const GenerationStats& s) override {
      seen.push_back(s.generation);
      if (s.generation == 5) cancel->cancel();
    }
  } sink;
  CancelToken cancel;
  sink.cancel = &cancel;
  auto r = run_genetic_algorithm(problem, {}, 1, 0, Phase::kGeneticAlgorithm, &sink, &cancel);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kCancelled);
  EXPECT_EQ(sink.seen, (std::vector<std::uint32_t>{1, 2, 3, 4, 5}));
}

TEST(GeneticAlgorithm, ReachesTheOptimumOfItsFitnessOnASmallProblem) {
  // Target = source sample set: the identity permutation has fitness exactly 1 and the GA
  // stops by the epsilon rule.
  const Fixture& f = Fixture::get();
  std::vector<SamplePair> phi;
  for (auto e : f.phi.source_extremities) phi.push_back({e, e});
  CorrespondenceProblem problem(f.source.samples, f.source.samples, phi, 0.125);
  auto r = run_genetic_algorithm(problem, {}, 3, 0, Phase::kGeneticAlgorithm, nullptr, nullptr);
  ASSERT_TRUE(r);
  EXPECT_GT(r->best_fitness, 1 - 0.01);
}

}  // namespace
}  // namespace isocorr
