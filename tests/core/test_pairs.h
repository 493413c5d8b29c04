// Shape pairs with exact ground truth, shared by the pipeline tests.
#pragma once

#include "isocorr/evaluation/evaluation.h"
#include "isocorr/matching/match_options.h"
#include "isocorr/matching/match_result.h"
#include "isocorr/mesh/procedural_shapes.h"

#include <algorithm>
#include <cstdint>
#include <vector>

namespace isocorr::testing {

// The smallest closed mesh: four vertices, four outward-facing triangles.
inline TriangleMesh tetrahedron() {
  TriangleMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return m;
}

// What prepare_pair takes: `samples` samples per shape, distances by `method` (edge paths unless
// a test says otherwise), the whole method rather than landmarks.
inline MatchOptions preparation(std::size_t samples, GeodesicMethod method = GeodesicMethod::kDijkstra) {
  MatchOptions o;
  o.samples = samples;
  o.geodesics = method;
  return o;
}

struct ShapePair {
  TriangleMesh source, target;
  GroundTruth gt;
};

// A result's matches judged against the pair's ground truth on the meshes themselves.
inline MapEvaluation evaluate(const ShapePair& p, const MatchResult& r) {
  VertexPairs pairs;
  for (const Match& m : r.matches) {
    pairs.source.push_back(m.source_vertex);
    pairs.target.push_back(m.target_vertex);
  }
  return *evaluate_map_on_meshes(p.source, p.target, pairs, &p.gt);
}

// The creature and a vertex-shuffled copy of itself (an exact isometry).
inline ShapePair permuted_creature(unsigned level = 4, double pose = 0.0, std::uint64_t seed = 11) {
  ShapePair p;
  p.source = make_creature({.subdivisions = level, .pose = pose});
  auto permuted = permute_vertices(p.source, seed);
  p.target = std::move(permuted.mesh);
  p.gt.target_of_source.assign(permuted.new_id.begin(), permuted.new_id.end());
  return p;
}

// Two poses of the creature (same ids; near-isometric). A finer `target_level` (0: `level`) remeshes
// the target: its first vertices are the coarser level's, at the same places, so the ground truth
// is still the identity on the source's ids.
inline ShapePair posed_creatures(unsigned level = 4, double pose_a = 0.0, double pose_b = 1.0,
                                 unsigned target_level = 0) {
  ShapePair p;
  p.source = make_creature({.subdivisions = level, .pose = pose_a});
  p.target = make_creature({.subdivisions = target_level ? target_level : level, .pose = pose_b});
  p.gt = identity_ground_truth(p.source.n_vertices());
  return p;
}

// The faces of `whole` whose vertices all lie below `fraction` of its extent along `axis`,
// unreferenced vertices dropped: a plane cut like a scanner's field of view. new_of_old[v] is
// the part's id of the whole's vertex v (-1 when cut away); old_of_new the way back.
struct CutMesh {
  TriangleMesh part;
  std::vector<std::int64_t> new_of_old;
  std::vector<std::uint32_t> old_of_new;
};
inline CutMesh cut_mesh(const TriangleMesh& whole, std::size_t axis, double fraction) {
  double lo = 1e300, hi = -1e300;
  for (const auto& p : whole.positions) {
    lo = std::min(lo, p[axis]);
    hi = std::max(hi, p[axis]);
  }
  const double limit = lo + fraction * (hi - lo);
  CutMesh out;
  out.new_of_old.assign(whole.n_vertices(), -1);
  for (const auto& t : whole.triangles) {
    bool keep = true;
    for (std::uint32_t v : t) keep = keep && whole.positions[v][axis] < limit;
    if (!keep) continue;
    Triangle nt{};
    for (std::size_t c = 0; c < 3; ++c) {
      const std::uint32_t v = t[c];
      if (out.new_of_old[v] < 0) {
        out.new_of_old[v] = static_cast<std::int64_t>(out.part.positions.size());
        out.part.positions.push_back(whole.positions[v]);
        out.old_of_new.push_back(v);
      }
      nt[c] = static_cast<std::uint32_t>(out.new_of_old[v]);
    }
    out.part.triangles.push_back(nt);
  }
  return out;
}

}  // namespace isocorr::testing
