// Shapes the project makes itself, with exact ground truth, for tests and the README demo
// (the benchmark meshes in ../shared/data may not be redistributed).
#pragma once

#include <cstdint>
#include <vector>

#include "isocorr/mesh/mesh.h"

namespace isocorr {

// Unit sphere from a subdivided icosahedron: 10 * 4^s + 2 vertices. Subdivision keeps the
// vertices of level s - 1 as the first ids, at the same positions.
TriangleMesh icosphere(unsigned subdivisions);

// Torus with major radius R, minor radius r, nu x nv vertices (nu, nv >= 3).
TriangleMesh torus(double major_radius, double minor_radius, unsigned nu, unsigned nv);

struct CreatureOptions {
  unsigned subdivisions = 4;  // icosphere level of the base (4: 2562 vertices, 5: 10242)
  double pose = 0.0;          // 0 = rest pose; 1 = every limb bent at its joint by ~50 degrees
                              // (negative bends the other way)
};

// An articulated, asymmetric creature: a body with a head, two arms, two legs and a tail of
// unequal lengths, so that it has no intrinsic symmetry. Different poses of the same level
// share vertex ids (ground truth: identity); levels s and s + 1 share ids below 10 * 4^s + 2
// at identical positions (ground truth for a finer remeshed copy: identity on that prefix).
// Bending keeps the limbs rigid beyond a short joint zone: near-isometric.
TriangleMesh make_creature(const CreatureOptions& options);

struct PermutedMesh {
  TriangleMesh mesh;
  std::vector<std::uint32_t> new_id;  // new_id[old vertex id] = id in `mesh`
};

// The same surface with vertex ids shuffled (seeded) and faces rewritten to match.
PermutedMesh permute_vertices(const TriangleMesh& mesh, std::uint64_t seed);

}  // namespace isocorr
