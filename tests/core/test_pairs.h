// Shape pairs with exact ground truth, shared by the pipeline tests.
#pragma once

#include "isocorr/evaluation/evaluation.h"
#include "isocorr/mesh/procedural_shapes.h"

namespace isocorr::testing {

struct ShapePair {
  TriangleMesh source, target;
  GroundTruth gt;
};

// The creature and a vertex-shuffled copy of itself (an exact isometry).
inline ShapePair permuted_creature(unsigned level = 4, double pose = 0.0, std::uint64_t seed = 11) {
  ShapePair p;
  p.source = make_creature({.subdivisions = level, .pose = pose});
  auto permuted = permute_vertices(p.source, seed);
  p.target = std::move(permuted.mesh);
  p.gt.target_of_source.assign(permuted.new_id.begin(), permuted.new_id.end());
  return p;
}

// Two poses of the creature (same ids; near-isometric).
inline ShapePair posed_creatures(unsigned level = 4, double pose_a = 0.0, double pose_b = 1.0) {
  ShapePair p;
  p.source = make_creature({.subdivisions = level, .pose = pose_a});
  p.target = make_creature({.subdivisions = level, .pose = pose_b});
  p.gt = identity_ground_truth(p.source.n_vertices());
  return p;
}

}  // namespace isocorr::testing
