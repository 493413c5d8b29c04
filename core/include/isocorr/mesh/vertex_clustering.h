// A coarse copy of a mesh by vertex clustering (Rossignac and Borrel 1993), for the landmarks
// mode: a grid of cubes over the mesh, each cube's vertices split into the groups connected
// inside the cube (so that two surface parts passing through one cube, two touching fingers,
// are never merged into one vertex and no geodesic shortcut appears), one vertex per group
// at the original vertex nearest the group's centroid, and the triangles whose corners fall
// into three different groups. Distances on the copy follow the original surface within about
// a cube's size; extremities, orientation and disk areas survive, fine detail does not.
#pragma once

#include <cstdint>
#include <vector>

#include "isocorr/mesh/mesh.h"
#include "isocorr/util/status.h"

namespace isocorr {

struct ClusteredMesh {
  TriangleMesh mesh;                           // one vertex per group, at its representative
  std::vector<std::uint32_t> original_vertex;  // per coarse vertex: the original vertex it is
  // Per original vertex: the coarse vertex of its group (~0u for a vertex in no triangle; the
  // identity when the mesh is kept as it is).
  std::vector<std::uint32_t> group;
};

// Clusters `mesh` into about `target_vertices` groups: the cube size is sqrt(area / target),
// so the count is near the target on a closed surface. Returns the mesh itself (identity
// ids) when it has no more vertices than the target. Fails with kInvalidArgument on a mesh
// without area or a zero target. O(V + F) expected (hashing).
Result<ClusteredMesh> cluster_vertices(const TriangleMesh& mesh, std::size_t target_vertices);

}  // namespace isocorr
