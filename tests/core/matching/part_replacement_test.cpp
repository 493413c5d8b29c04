// A part's matches placed again by its distance bounds (part_replacement.h): matches sent
// elsewhere come back where the part's distances put them, right ones stay, and a complete
// shape is left alone. (What it gains on range views and cuts: docs/algorithm.md, Partial shapes.)
#include "isocorr/matching/part_replacement.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "isocorr/matching/partiality.h"
#include "isocorr/mesh/procedural_shapes.h"
#include "isocorr/sampling/shape_preparation.h"
#include "test_pairs.h"

namespace isocorr {
namespace {

struct CutPart {
  testing::CutMesh cut;
  Result<PreparedShape> part, whole;
  DistanceBounds bounds;
  std::vector<std::uint32_t> truth;  // the whole's vertex of each part sample
  CutPart()
      : cut(testing::cut_mesh(make_creature({.subdivisions = 4}), 1, 0.6)),
        part(prepare_shape(cut.part, 60)),
        whole(prepare_shape(make_creature({.subdivisions = 4}), 60)) {
    if (!part || !whole) return;
    const SurfaceOpenness open = surface_openness(part->mesh, part->graph);
    bounds = DistanceBounds::of_part(part->mesh, part->rows, open.boundary_vertices, part->diameter);
    for (std::uint32_t v : part->samples.vertices()) truth.push_back(cut.old_of_new[v]);
  }
  // The whole's rows from `images` (Dijkstra, mesh units).
  GeodesicRows rows(const std::vector<std::uint32_t>& images) const {
    GeodesicRows out(whole->mesh.n_vertices());
    for (std::uint32_t v : images) out.compute(whole->graph, DistanceSolver{}, v);
    return out;
  }
};

TEST(PartReplacement, MatchesSentAcrossTheBodyComeBackAndRightOnesStay) {
  const CutPart c;
  ASSERT_TRUE(c.part && c.whole);
  ASSERT_FALSE(c.bounds.exact());
  // The five samples nearest the cut, sent to whole vertices the part does not hold, far from
  // where they belong.
  const std::size_t n = c.truth.size();
  std::vector<std::uint32_t> order(n);
  for (std::uint32_t i = 0; i < n; ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](auto a, auto b) { return c.bounds.margins()[a] < c.bounds.margins()[b]; });
  std::vector<std::uint32_t> images = c.truth;
  const double diameter = c.whole->diameter;
  std::vector<std::uint32_t> wrong(order.begin(), order.begin() + 5);
  for (std::size_t k = 0; k < wrong.size(); ++k) {
    const GeodesicRows from = c.rows({c.truth[wrong[k]]});
    std::uint32_t far = 0;
    for (std::uint32_t v = 0; v < c.whole->mesh.n_vertices(); ++v) {
      const bool cut_away = c.cut.new_of_old[v] < 0;
      const double d = from.row(0)[v];
      if (cut_away && d > 0.25 * diameter && d < 0.25 * diameter + 0.05 * diameter * static_cast<double>(1 + k)) far = v;
    }
    ASSERT_GT(from.row(0)[far], 0.2 * diameter);
    images[wrong[k]] = far;
  }
  GeodesicRows rows = c.rows(images);
  const PartReplacement moved =
      replace_by_bounds(c.part->samples, c.bounds, c.part->diameter, c.whole->graph, DistanceSolver{}, rows, 2);
  EXPECT_GE(moved.moves, wrong.size());
  EXPECT_GE(moved.rounds, 1u);
  EXPECT_LE(moved.rounds, kMaxReplacementRounds);
  const double spacing = c.whole->samples.median_spacing() * diameter;
  for (std::uint32_t i = 0; i < n; ++i) {
    const GeodesicRows at = c.rows({c.truth[i]});
    EXPECT_LE(at.row(0)[rows.source(i)], spacing) << "sample " << i;
  }
  // The same moves on one thread.
  GeodesicRows again = c.rows(images);
  replace_by_bounds(c.part->samples, c.bounds, c.part->diameter, c.whole->graph, DistanceSolver{}, again, 1);
  for (std::uint32_t i = 0; i < n; ++i) EXPECT_EQ(again.source(i), rows.source(i));
}

TEST(PartReplacement, ARightMapAndACompleteShapeAreLeftAsTheyAre) {
  const CutPart c;
  ASSERT_TRUE(c.part && c.whole);
  GeodesicRows rows = c.rows(c.truth);
  EXPECT_EQ(replace_by_bounds(c.part->samples, c.bounds, c.part->diameter, c.whole->graph, DistanceSolver{}, rows, 2)
                .moves,
            0u);
  // Exact bounds (no boundary): nothing moves, even a wrong image.
  std::vector<std::uint32_t> images = c.truth;
  std::swap(images[0], images[1]);
  GeodesicRows swapped = c.rows(images);
  const PartReplacement none =
      replace_by_bounds(c.part->samples, DistanceBounds{}, c.part->diameter, c.whole->graph, DistanceSolver{}, swapped, 2);
  EXPECT_EQ(none.moves, 0u);
  EXPECT_EQ(swapped.source(0), c.truth[1]);
}

}  // namespace
}  // namespace isocorr
