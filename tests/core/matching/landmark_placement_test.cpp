// Landmarks checked against their neighbours' images (landmark_placement.h): a landmark sent
// to the wrong limb is placed back where its distances to its neighbours' images fit, and a
// landmark whose image fits stays where it is. (How often this fixes a landmark set of the real
// benchmark pairs is measured in docs/algorithm.md, Landmarks.)
#include "isocorr/matching/landmark_placement.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>

#include "isocorr/mesh/procedural_shapes.h"
#include "isocorr/sampling/shape_preparation.h"

namespace isocorr {
namespace {

// Two poses of the creature (same vertex ids: ground truth is the identity) and, for each
// source sample, the target sample nearest to its true image.
struct PosedPair {
  PreparedShape source, target;
  std::vector<std::uint32_t> truth;
};

PosedPair posed_pair() {
  auto source = prepare_shape(make_creature({.subdivisions = 3}), 60);
  auto target = prepare_shape(make_creature({.subdivisions = 3, .pose = 1.0}), 60);
  EXPECT_TRUE(source && target);
  PosedPair p{std::move(*source), std::move(*target), {}};
  for (std::size_t i = 0; i < p.source.samples.size(); ++i) {
    const std::uint32_t v = p.source.samples.vertex(i);
    std::uint32_t best = 0;
    for (std::uint32_t j = 1; j < p.target.samples.size(); ++j) {
      if (p.target.rows.row(j)[v] < p.target.rows.row(best)[v]) best = j;
    }
    p.truth.push_back(best);
  }
  return p;
}

TEST(LandmarkPlacement, ALandmarkOnTheWrongLimbIsPlacedBackAndTheRightOnesStay) {
  const PosedPair p = posed_pair();
  const std::vector<std::uint32_t> landmarks = {0, 1, 2, 3, 4};  // farthest point samples: the tips
  std::vector<std::uint32_t> map = p.truth;
  // Landmark 0's image on the target sample farthest from its true image.
  const std::uint32_t right = map[landmarks[0]];
  std::uint32_t wrong = 0;
  for (std::uint32_t j = 1; j < p.target.samples.size(); ++j) {
    if (p.target.samples.distance(right, j) > p.target.samples.distance(right, wrong)) wrong = j;
  }
  map[landmarks[0]] = wrong;

  const auto images = place_landmarks(p.source.samples, p.target.samples, landmarks, map);
  ASSERT_EQ(images.size(), landmarks.size());
  EXPECT_NE(images[0], wrong);
  EXPECT_LE(p.target.samples.distance(images[0], right), p.target.samples.median_spacing())
      << "placed within the sampling's precision of its true image";
  for (std::size_t k = 1; k < landmarks.size(); ++k) EXPECT_EQ(images[k], map[landmarks[k]]) << "landmark " << k;
  // The same input, the same images.
  EXPECT_EQ(place_landmarks(p.source.samples, p.target.samples, landmarks, map), images);
}

TEST(LandmarkPlacement, ARightMapIsLeftAsItIs) {
  const PosedPair p = posed_pair();
  const std::vector<std::uint32_t> landmarks = {0, 1, 2, 3, 4, 5};
  std::vector<std::uint32_t> expected;
  for (std::uint32_t s : landmarks) expected.push_back(p.truth[s]);
  EXPECT_EQ(place_landmarks(p.source.samples, p.target.samples, landmarks, p.truth), expected);
}

TEST(LandmarkPlacement, AMapOfTheWrongSizeGivesNothing) {
  const PosedPair p = posed_pair();
  const std::vector<std::uint32_t> landmarks = {0, 1, 2};
  const std::vector<std::uint32_t> short_map(p.source.samples.size() - 1, 0);
  EXPECT_TRUE(place_landmarks(p.source.samples, p.target.samples, landmarks, short_map).empty());
}

TEST(SampleSetSpacing, IsTheMedianNearestSampleDistance) {
  std::vector<double> d = {0, 1, 3, 6,  //
                           1, 0, 2, 5,  //
                           3, 2, 0, 3,  //
                           6, 5, 3, 0};
  auto s = SampleSet::from_matrix({0, 1, 2, 3}, d, 6.0);
  ASSERT_TRUE(s);
  // Nearest distances 1, 1, 2, 3 (over 6): the upper median, 2 / 6.
  EXPECT_NEAR(s->median_spacing(), 2.0 / 6.0, 1e-7);
}

}  // namespace
}  // namespace isocorr
