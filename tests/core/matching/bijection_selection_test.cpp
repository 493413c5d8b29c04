// Choosing phi among its alternatives: each alternative scored by the map it leads to, the
// orientation-keeping ones preferred, the choice reproducible and reported with its margin.
#include "isocorr/matching/bijection_selection.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "isocorr/ga/correspondence_problem.h"
#include "isocorr/mesh/procedural_shapes.h"
#include "isocorr/sampling/shape_preparation.h"
#include "test_pairs.h"

namespace isocorr {
namespace {

struct Fixture {
  PreparedShape source, target;
  InitialBijection phi;
  static const Fixture& posed() {
    static const Fixture f = [] {
      auto pair = testing::posed_creatures(3, 0.0, 0.6);
      Fixture x{*prepare_shape(pair.source, 40), *prepare_shape(pair.target, 40), {}};
      x.phi = *find_initial_bijection(x.source.samples, x.target.samples, {}, 5, nullptr, nullptr);
      return x;
    }();
    return f;
  }
};

TEST(BijectionSelection, RefiningAnExactMapKeepsIt) {
  const auto& f = Fixture::posed();
  const std::size_t n = f.source.samples.size();
  std::vector<std::uint32_t> identity(n);
  for (std::uint32_t i = 0; i < n; ++i) identity[i] = i;
  EXPECT_EQ(refine_assignment(f.source.samples, f.source.samples, identity, {}, 3), identity);
}

// The polish limited to each sample's nearest targets (beyond N = 100 in a match): an exact map
// stays exact, a limit of M or more is no limit, and the thread count changes nothing.
TEST(BijectionSelection, RefiningAmongNearestTargetsKeepsAnExactMapAndIgnoresThreads) {
  const auto& f = Fixture::posed();
  const std::size_t n = f.source.samples.size();
  std::vector<std::uint32_t> identity(n);
  for (std::uint32_t i = 0; i < n; ++i) identity[i] = i;
  EXPECT_EQ(refine_assignment(f.source.samples, f.source.samples, identity, {}, 3, {},
                              {.max_targets_per_match = 8, .threads = 2}),
            identity);
  CorrespondenceProblem problem(f.source.samples, f.target.samples, f.phi.pairs, 0.125);
  std::vector<std::uint32_t> start(n);
  for (std::uint32_t i = 0; i < n; ++i) start[i] = i;
  std::vector<std::uint32_t> taken(n, 0);
  const auto full = refine_assignment(f.source.samples, f.target.samples, start, {}, 3);
  EXPECT_EQ(refine_assignment(f.source.samples, f.target.samples, start, {}, 3, {}, {.max_targets_per_match = n}), full);
  const auto one = refine_assignment(f.source.samples, f.target.samples, start, {}, 3, {},
                                     {.max_targets_per_match = 10, .threads = 1});
  const auto two = refine_assignment(f.source.samples, f.target.samples, start, {}, 3, {},
                                     {.max_targets_per_match = 10, .threads = 2});
  EXPECT_EQ(one, two);
  for (std::uint32_t j : one) taken[j] += 1;
  EXPECT_TRUE(std::all_of(taken.begin(), taken.end(), [](std::uint32_t k) { return k == 1; }));  // a bijection
}

TEST(BijectionSelection, EveryAlternativeIsScoredAndTheChoiceIsAFinalist) {
  const auto& f = Fixture::posed();
  const BijectionChoice c = choose_bijection({.source = f.source.samples, .target = f.target.samples, .candidates = f.phi.alternatives, .source_shape = &f.source, .target_shape = &f.target},
                                  {}, AdaptiveSamplingOptions{}, MatchContext{});
  const std::size_t m = f.phi.alternatives.size();
  ASSERT_EQ(c.scores.size(), m);
  ASSERT_EQ(c.maps.size(), m);
  const std::size_t n = f.source.samples.size();
  for (const auto& map : c.maps) {
    ASSERT_EQ(map.size(), n);
    EXPECT_EQ(std::set<std::uint32_t>(map.begin(), map.end()).size(), n) << "each map is a bijection";
  }
  ASSERT_FALSE(c.finalists.empty());
  EXPECT_NE(std::find(c.finalists.begin(), c.finalists.end(), c.chosen), c.finalists.end());
  EXPECT_TRUE(c.orientation_used) << "the creature's normals can be trusted";
  EXPECT_GE(c.scores[c.chosen].orientation, 0.5) << "the chosen map keeps orientation";
  EXPECT_GE(c.runner_up_gap, 0.0);
  // The chosen map is close to the truth (identity ids on two poses of one creature).
  std::size_t right = 0;
  for (std::size_t i = 0; i < n; ++i) {
    // The meshes' samples differ: an image is right when it lies near the true vertex.
    const std::uint32_t truth = f.source.samples.vertex(i);
    const auto row = f.target.rows.row(c.maps[c.chosen][i]);
    right += row[truth] / f.target.diameter < 0.1 ? 1 : 0;
  }
  EXPECT_GE(right, n * 2 / 3) << "the map phi leads to, before the GA and adaptive sampling";
}

TEST(BijectionSelection, WithSampleSetsOnlyTheLowestScoreWins) {
  const auto& f = Fixture::posed();
  const BijectionChoice c = choose_bijection({.source = f.source.samples, .target = f.target.samples, .candidates = f.phi.alternatives, .source_shape = nullptr, .target_shape = nullptr},
                                  {}, AdaptiveSamplingOptions{}, MatchContext{});
  EXPECT_FALSE(c.orientation_used);
  for (std::size_t k = 0; k < c.scores.size(); ++k) EXPECT_LE(c.scores[c.chosen].score, c.scores[k].score + 1e-12);
}

TEST(BijectionSelection, TheChoiceDoesNotDependOnTheThreadCount) {
  const auto& f = Fixture::posed();
  MatchContext one, two;
  one.threads = 1;
  two.threads = 2;
  const auto a = choose_bijection({.source = f.source.samples, .target = f.target.samples, .candidates = f.phi.alternatives, .source_shape = &f.source, .target_shape = &f.target},
                                  {}, {}, one);
  const auto b = choose_bijection({.source = f.source.samples, .target = f.target.samples, .candidates = f.phi.alternatives, .source_shape = &f.source, .target_shape = &f.target},
                                  {}, {}, two);
  EXPECT_EQ(a.chosen, b.chosen);
  EXPECT_EQ(a.maps, b.maps);
  EXPECT_EQ(a.finalists, b.finalists);
}

TEST(BijectionSelection, FinalistsLeftOverAfterWholeRoundsAreScreenedAsOnOneThread) {
  // Three finalists screened (any distinct maps within 10x of the best score): on two threads
  // the third runs after the first two on both threads, on three each on its own; the scores
  // and screened maps are the one-thread run's.
  // A torus onto itself turned: its turns and flips keep every distance, so phi's alternatives
  // lead to many distinct maps that keep orientation.
  static const Fixture f = [] {
    const TriangleMesh t = torus(2.0, 0.7, 40, 16);
    Fixture x{*prepare_shape(t, 40), *prepare_shape(permute_vertices(t, 3).mesh, 40), {}};
    x.phi = *find_initial_bijection(x.source.samples, x.target.samples, {}, 5, nullptr, nullptr);
    return x;
  }();
  SelectionOptions options;
  options.screening_sweeps = 2;
  options.finalist_ratio = 10;
  std::vector<BijectionChoice> runs;
  for (unsigned threads : {1u, 2u, 3u}) {
    MatchContext context;
    context.threads = threads;
    runs.push_back(choose_bijection({.source = f.source.samples, .target = f.target.samples, .candidates = f.phi.alternatives,
                                     .source_shape = &f.source, .target_shape = &f.target},
                                    options, {}, context));
  }
  ASSERT_EQ(runs[0].finalists.size(), 3u);
  for (std::size_t t = 1; t < runs.size(); ++t) {
    EXPECT_EQ(runs[t].chosen, runs[0].chosen);
    EXPECT_EQ(runs[t].finalist_targets, runs[0].finalist_targets);
    for (std::size_t k : runs[0].finalists) {
      EXPECT_EQ(runs[t].scores[k].screened_d_iso, runs[0].scores[k].screened_d_iso);
      EXPECT_EQ(runs[t].scores[k].screened_area_mismatch, runs[0].scores[k].screened_area_mismatch);
    }
  }
}

}  // namespace
}  // namespace isocorr
