// Whether a map keeps orientation: the check that tells a left-right mirrored map from the true
// one (orientation.h says why turning senses see what distances cannot).
#pragma once

#include <cstdint>
#include <span>

#include "isocorr/descriptors/orientation.h"
#include "isocorr/mesh/mesh.h"
#include "isocorr/sampling/sample_set.h"

namespace isocorr {

// Share of local triples whose turning sense the map keeps: for each matched source sample i
// and pairs of its `neighbours` nearest matched samples (geodesically, on the source), compare
// sign(n_i . ((p_j - p_i) x (p_l - p_i))) with the same on the target. ~1 for an orientation-
// preserving map, ~0 for a mirrored one, ~0.5 for noise. `target_of[i]` is the target vertex
// of source sample i. O(N^2 + N k^2).
// A map whose score is below this reverses more triples than it keeps: a mirror (noise sits at
// 0.5, a right map near 1, a mirrored one near 0). Not fitted: the midpoint between the two.
inline constexpr double kReversedBelow = 0.5;

double orientation_consistency(const TriangleMesh& source, const VertexNormals& source_normals,
                               const SampleSet& source_samples, const TriangleMesh& target,
                               const VertexNormals& target_normals,
                               std::span<const std::uint32_t> target_of, std::size_t neighbours = 4,
                               std::size_t skip = 0);

}  // namespace isocorr
