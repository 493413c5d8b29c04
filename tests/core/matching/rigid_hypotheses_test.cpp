// Initial bijections of a part from rigid alignments (rigid_hypotheses.h): a part cut from the
// whole in another pose of its limbs lands on it by a rotation and translation, and the best
// hypotheses match the part's samples to where they truly are. (How often this fixes a real
// partial pair is measured in docs/algorithm.md, Partial shapes.)
#include "isocorr/matching/rigid_hypotheses.h"

#include <gtest/gtest.h>

#include <cmath>

#include "isocorr/mesh/procedural_shapes.h"
#include "isocorr/sampling/shape_preparation.h"
#include "test_pairs.h"

namespace isocorr {
namespace {

// The whole's vertices turned and moved: a rigid motion the hypotheses must see through.
TriangleMesh moved(TriangleMesh mesh) {
  const double c = std::cos(0.7), s = std::sin(0.7);
  for (Vec3& p : mesh.positions) p = {c * p[0] - s * p[1] + 0.3, s * p[0] + c * p[1] - 0.2, p[2] + 0.5};
  return mesh;
}

// The search's input from a prepared part and whole: their samples' positions (and the part's
// normals), the whole's every vertex and normal. Holds the vectors the input's spans view.
struct SearchInput {
  std::vector<Vec3> points, normals, whole_points;
  RigidHypothesesInput input;
  SearchInput(const PreparedShape& part, const PreparedShape& whole)
      : points(positions(part)), normals(sample_normals(part)), whole_points(positions(whole)),
        input{part.samples, points, normals, whole_points, whole.mesh.positions, whole.normals.normals} {}
  static std::vector<Vec3> positions(const PreparedShape& s) {
    std::vector<Vec3> out;
    for (std::uint32_t v : s.samples.vertices()) out.push_back(s.mesh.positions[v]);
    return out;
  }
  static std::vector<Vec3> sample_normals(const PreparedShape& s) {
    std::vector<Vec3> out;
    for (std::uint32_t v : s.samples.vertices()) out.push_back(s.normals.normals[v]);
    return out;
  }
};

TEST(RigidHypotheses, APartOfAnotherPoseLandsWhereItTrulyIs) {
  const TriangleMesh whole_mesh = make_creature({.subdivisions = 4, .pose = 0.5});
  const TriangleMesh rest = make_creature({.subdivisions = 4});  // same ids, limbs elsewhere
  const auto cut = testing::cut_mesh(moved(rest), 1, 0.6);
  auto part = prepare_shape(cut.part, 60);
  auto whole = prepare_shape(whole_mesh, 120);
  ASSERT_TRUE(part && whole);
  const SearchInput search(*part, *whole);
  const RigidHypothesesInput& input = search.input;
  const auto hypotheses = rigid_hypotheses(input, 7, kRigidHypotheses, 2);
  ASSERT_FALSE(hypotheses.empty());
  EXPECT_LE(hypotheses.size(), kRigidHypotheses);
  for (std::size_t h = 1; h < hypotheses.size(); ++h) EXPECT_LE(hypotheses[h - 1].d_iso, hypotheses[h].d_iso);
  // The best: every pair's whole sample within two sample spacings of the true image of its
  // part sample (the part's vertex k is the whole's vertex old_of_new[k]).
  const double spacing = whole->samples.median_spacing() * whole->samples.diameter();
  for (const SamplePair& p : hypotheses[0].pairs) {
    const std::uint32_t truth = cut.old_of_new[part->samples.vertex(p.source)];
    const double off = whole->rows.row(p.target)[truth];
    EXPECT_LE(off, 2 * spacing) << "part sample " << p.source;
  }
  for (const BijectionCandidate& h : hypotheses) {
    EXPECT_GE(h.pairs.size(), 3u);
    for (std::size_t a = 0; a < h.pairs.size(); ++a) {
      for (std::size_t b = 0; b < a; ++b) EXPECT_NE(h.pairs[a].target, h.pairs[b].target);
    }
  }
  // The same seed, the same hypotheses, on any number of threads.
  const auto again = rigid_hypotheses(input, 7, kRigidHypotheses, 1);
  ASSERT_EQ(again.size(), hypotheses.size());
  for (std::size_t h = 0; h < again.size(); ++h) EXPECT_EQ(again[h].pairs, hypotheses[h].pairs);
}

TEST(RigidHypotheses, OneSearchServesEverySamplingOfTheWhole) {
  // The motions depend on the part's samples and the whole's surface only: one search, then the
  // hypotheses of two samplings of the whole (120 and 200 samples), each the one-call result.
  const TriangleMesh whole_mesh = make_creature({.subdivisions = 4, .pose = 0.5});
  const auto cut = testing::cut_mesh(moved(make_creature({.subdivisions = 4})), 1, 0.6);
  auto part = prepare_shape(cut.part, 60);
  auto coarse = prepare_shape(whole_mesh, 120);
  auto fine = prepare_shape(whole_mesh, 200);
  ASSERT_TRUE(part && coarse && fine);
  const SearchInput on_coarse(*part, *coarse), on_fine(*part, *fine);
  const RigidMotions motions = search_rigid_motions(on_coarse.input, 7, 2);
  ASSERT_FALSE(motions.empty());
  for (const SearchInput* search : {&on_coarse, &on_fine}) {
    const auto shared = rigid_hypotheses(search->input, motions, kRigidHypotheses);
    const auto alone = rigid_hypotheses(search->input, 7, kRigidHypotheses, 1);
    ASSERT_FALSE(alone.empty());
    ASSERT_EQ(shared.size(), alone.size());
    for (std::size_t h = 0; h < alone.size(); ++h) {
      EXPECT_EQ(shared[h].pairs, alone[h].pairs);
      EXPECT_EQ(shared[h].d_iso, alone[h].d_iso);
    }
  }
  // Another part's samples: nothing from these motions.
  auto other = prepare_shape(cut.part, 40);
  ASSERT_TRUE(other);
  EXPECT_TRUE(rigid_hypotheses(SearchInput(*other, *coarse).input, motions, kRigidHypotheses).empty());
}

TEST(RigidHypotheses, ASphereWhereEveryTripleFitsStaysBounded) {
  // On a sphere every triple of the part fits everywhere and every motion lands: the search's
  // bounds (motions per triple, grid cells) keep it to seconds and its output to `count`.
  const TriangleMesh sphere = icosphere(4);
  const auto cap = testing::cut_mesh(sphere, 2, 0.5);
  auto part = prepare_shape(cap.part, 40);
  auto whole = prepare_shape(sphere, 80);
  ASSERT_TRUE(part && whole);
  const SearchInput search(*part, *whole);
  const auto hypotheses = rigid_hypotheses(search.input, 3, kRigidHypotheses, 2);
  EXPECT_LE(hypotheses.size(), kRigidHypotheses);
}

TEST(RigidHypotheses, NothingFromInputsThatDisagree) {
  const TriangleMesh mesh = make_creature({.subdivisions = 3});
  auto shape = prepare_shape(mesh, 30);
  ASSERT_TRUE(shape);
  std::vector<Vec3> points(shape->samples.size()), normals(shape->samples.size() - 1);
  const RigidHypothesesInput input{shape->samples, points, normals, points, mesh.positions, shape->normals.normals};
  EXPECT_TRUE(rigid_hypotheses(input, 1, kRigidHypotheses, 1).empty());
}

}  // namespace
}  // namespace isocorr
