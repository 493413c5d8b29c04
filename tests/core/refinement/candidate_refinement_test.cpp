#include "isocorr/refinement/candidate_refinement.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <span>

#include "isocorr/refinement/locality_weights.h"
#include "isocorr/sampling/shape_preparation.h"
#include "isocorr/mesh/vertex_clustering.h"
#include "test_pairs.h"

namespace isocorr {
namespace {

// Source: 40 FPS samples of a creature; target: a posed copy (same ids), each matched target
// sample shifted the same way (two steps towards +x): the coherent error a GA leaves.
struct ShiftedMap {
  testing::ShapePair pair = testing::posed_creatures(4, 0.0, 0.5);
  Result<PreparedShape> s = prepare_shape(pair.source, 40);
  Result<PreparedShape> t = prepare_shape(pair.target, 40);
  GeodesicRows rows;

  ShiftedMap() {
    rows = GeodesicRows(t->graph.n_vertices());
    DijkstraWorkspace work;
    std::set<std::uint32_t> used;
    for (std::size_t i = 0; i < 40; ++i) {
      std::uint32_t v = s->samples.vertex(i);
      for (int step = 0; step < 2; ++step) {
        std::uint32_t best = v;
        for (const auto& nb : t->graph.neighbors(v)) {
          if (t->mesh.positions[nb.vertex][0] > t->mesh.positions[best][0] && !used.count(nb.vertex)) best = nb.vertex;
        }
        v = best;
      }
      used.insert(v);
      rows.compute(t->graph, v, work);
    }
  }
  double energy(std::span<const float> w) const {  // locality-weighted D_iso of the map
    double total = 0, weight = 0;
    for (std::size_t i = 0; i < 40; ++i) {
      for (std::size_t l = 0; l < 40; ++l) {
        if (l == i) continue;
        const double dt = 0.5 * (rows.row(i)[rows.source(l)] + rows.row(l)[rows.source(i)]) / t->diameter;
        total += w[i * 40 + l] * std::abs(s->samples.distance(i, l) - dt);
        weight += w[i * 40 + l];
      }
    }
    return total / weight;
  }
  double error() const {  // mean normalised distance of the matches from the truth
    double e = 0;
    for (std::size_t i = 0; i < 40; ++i) e += rows.row(i)[s->samples.vertex(i)] / t->diameter;
    return e / 40;
  }
};

TEST(CandidateRefinement, MovesACoherentlyShiftedMapBackTogether) {
  ShiftedMap m;
  ASSERT_TRUE(m.s && m.t);
  const double before = m.error();
  auto clusters = cluster_vertices(m.t->mesh, 160);
  ASSERT_TRUE(clusters);
  const auto weights = locality_weights(m.s->samples, 0.2);
  const double energy_before = m.energy(weights);
  auto r = refine_on_candidates({.source = m.s->samples, .target_graph = m.t->graph, .target_diameter = m.t->diameter, .candidates = clusters->original_vertex, .solver = nullptr, .weights = weights},
                                m.rows, {.max_rounds = 5}, {.threads = 2, .cancel = nullptr});
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_GE(r->rounds, 1u);
  EXPECT_GT(r->moves, 0u);
  EXPECT_LT(m.error(), 0.7 * before) << "before " << before;
  EXPECT_LT(m.energy(weights), energy_before);  // a round that raises it is undone
  std::set<std::uint32_t> distinct;
  DijkstraWorkspace work;
  GeodesicRows fresh(m.t->graph.n_vertices());
  for (std::size_t i = 0; i < 40; ++i) {
    distinct.insert(m.rows.source(i));
    fresh.compute(m.t->graph, m.rows.source(i), work);
    EXPECT_EQ(fresh.row(i)[17], m.rows.row(i)[17]);  // rows were recomputed at the new vertices
  }
  EXPECT_EQ(distinct.size(), 40u);  // still a bijection
}

// Each match among its 30 nearest candidates only (of ~200: the costs four candidates at a time
// and the rest one by one): the shifted map still comes back, and on any thread count the same.
TEST(CandidateRefinement, AmongItsNearestCandidatesOnlyAMatchStillComesBackOnAnyThreadCount) {
  std::vector<std::uint32_t> moved_to[2];
  for (unsigned threads : {1u, 2u}) {
    ShiftedMap m;
    ASSERT_TRUE(m.s && m.t);
    const double before = m.error();
    auto clusters = cluster_vertices(m.t->mesh, 160);
    ASSERT_TRUE(clusters);
    ASSERT_GT(clusters->original_vertex.size(), 100u);
    const auto weights = locality_weights(m.s->samples, 0.2);
    auto r = refine_on_candidates({.source = m.s->samples, .target_graph = m.t->graph, .target_diameter = m.t->diameter, .candidates = clusters->original_vertex, .solver = nullptr, .weights = weights},
                                  m.rows, {.max_rounds = 5, .max_candidates_per_match = 30}, {.threads = threads, .cancel = nullptr});
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_GT(r->moves, 0u);
    EXPECT_LT(m.error(), 0.7 * before) << "before " << before;
    moved_to[threads - 1] = m.rows.sources();
  }
  EXPECT_EQ(moved_to[0], moved_to[1]);
}

TEST(CandidateRefinement, AnExactMapOfAnIsometricCopyStaysExact) {
  const auto pair = testing::permuted_creature(4);
  auto s = prepare_shape(pair.source, 40);
  auto t = prepare_shape(pair.target, 40);
  ASSERT_TRUE(s && t);
  GeodesicRows rows(t->graph.n_vertices());
  DijkstraWorkspace work;
  for (std::size_t i = 0; i < 40; ++i) rows.compute(t->graph, static_cast<std::uint32_t>(pair.gt.target_of_source[s->samples.vertex(i)]), work);
  const auto exact = rows.sources();
  auto clusters = cluster_vertices(t->mesh, 160);
  ASSERT_TRUE(clusters);
  auto r = refine_on_candidates({.source = s->samples, .target_graph = t->graph, .target_diameter = t->diameter, .candidates = clusters->original_vertex, .solver = nullptr, .weights = locality_weights(s->samples, 0.2)},
                                rows, {.max_rounds = 5}, {.threads = 2, .cancel = nullptr});
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(rows.sources(), exact);
  EXPECT_EQ(r->moves, 0u);
}

TEST(CandidateRefinement, WithoutOtherCandidatesNothingMovesAndBadInputIsRefused) {
  ShiftedMap m;
  ASSERT_TRUE(m.s && m.t);
  const auto sources = m.rows.sources();
  // The matches' own vertices only: the best bijection may permute them, never leave them.
  auto r = refine_on_candidates({.source = m.s->samples, .target_graph = m.t->graph, .target_diameter = m.t->diameter, .candidates = {}, .solver = nullptr, .weights = {}},
                                m.rows, {.max_rounds = 3}, {.threads = 1, .cancel = nullptr});
  ASSERT_TRUE(r);
  EXPECT_EQ(std::set<std::uint32_t>(m.rows.sources().begin(), m.rows.sources().end()),
            std::set<std::uint32_t>(sources.begin(), sources.end()));
  const std::uint32_t outside[] = {static_cast<std::uint32_t>(m.t->graph.n_vertices())};
  auto bad = refine_on_candidates({.source = m.s->samples, .target_graph = m.t->graph, .target_diameter = m.t->diameter, .candidates = outside, .solver = nullptr, .weights = {}},
                                m.rows, {.max_rounds = 3}, {.threads = 1, .cancel = nullptr});
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("not on the mesh"), std::string::npos);
  GeodesicRows short_rows(m.t->graph.n_vertices());
  EXPECT_FALSE(refine_on_candidates({.source = m.s->samples, .target_graph = m.t->graph, .target_diameter = m.t->diameter, .candidates = {}, .solver = nullptr, .weights = {}},
                                short_rows, {.max_rounds = 3}, {.threads = 1, .cancel = nullptr}));
  CancelToken cancel;
  cancel.cancel();
  auto stopped = refine_on_candidates({.source = m.s->samples, .target_graph = m.t->graph, .target_diameter = m.t->diameter, .candidates = {}, .solver = nullptr, .weights = {}},
                                m.rows, {.max_rounds = 3}, {.threads = 1, .cancel = &cancel});
  ASSERT_FALSE(stopped);
  EXPECT_EQ(stopped.error().code, ErrorCode::kCancelled);
}

}  // namespace
}  // namespace isocorr
