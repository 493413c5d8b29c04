// Orientation: what intrinsic distances cannot see. On an oriented surface a reflection
// reverses the turning sense of neighbours around a point and an isometric deformation keeps
// it, so comparing turning senses across a map tells a left-right flip from the true map.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "isocorr/mesh/edge_graph.h"
#include "isocorr/mesh/mesh.h"
#include "isocorr/sampling/sample_set.h"

namespace isocorr {

struct VertexNormals {
  std::vector<Vec3> normals;        // unit outward normal per vertex (zero where undefined)
  bool trusted = false;             // false: orientation of the largest component is unreliable
  std::size_t faces_reoriented = 0; // faces whose winding disagreed with their neighbours
  std::string note;                 // why it is not trusted, or what was repaired
};

// Orients every face consistently with its neighbours (breadth-first over edges shared by
// exactly two faces), then makes each component's normals point outward (positive signed
// volume), and averages area-weighted face normals at the vertices. Not trusted when the
// largest component is non-orientable, or encloses almost no volume (an open sheet).
// O(F log F).
VertexNormals compute_vertex_normals(const TriangleMesh& mesh);

// Share of local triples whose turning sense the map keeps: for each matched source sample i
// and pairs of its `neighbours` nearest matched samples (geodesically, on the source), compare
// sign(n_i . ((p_j - p_i) x (p_l - p_i))) with the same on the target. ~1 for an orientation-
// preserving map, ~0 for a mirrored one, ~0.5 for noise. `target_of[i]` is the target vertex
// of source sample i. O(N^2 + N k^2).
double orientation_consistency(const TriangleMesh& source, const VertexNormals& source_normals,
                               const SampleSet& source_samples, const TriangleMesh& target,
                               const VertexNormals& target_normals,
                               std::span<const std::uint32_t> target_of, std::size_t neighbours = 4,
                               std::size_t skip = 0);

}  // namespace isocorr
