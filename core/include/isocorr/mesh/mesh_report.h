// A mesh's report (MeshReport, mesh.h) and the connectivity counts it states, from the faces
// alone: what a caller needs when it reports on a mesh it will not search (a large mesh whose
// landmarks come from a coarse copy), without building the mesh's EdgeGraph.
#pragma once

#include <cstddef>

#include "isocorr/mesh/mesh.h"

namespace isocorr {

// The connectivity a report states; each field means what MeshReport's field of the same name
// means (components of the edge graph, a vertex in no face being a component of its own).
struct MeshTopology {
  std::size_t n_components = 0;
  std::size_t largest_component_size = 0;
  std::size_t unreferenced_vertices = 0;
  std::size_t boundary_edges = 0;     // edges with exactly one incident face
  std::size_t nonmanifold_edges = 0;  // edges with three or more incident faces
};

// The counts of `mesh` from its faces: the same numbers EdgeGraph::build(mesh) finds (its
// n_components, component_size(0), vertices without neighbours, n_boundary_edges,
// n_nonmanifold_edges), with neither its adjacency nor its edge lengths. O(V + F) time (a
// counting sort of the face sides by their lower vertex, a union-find over them), 12 F + 8 V
// bytes transiently. Precondition: check_mesh(mesh) passed (ids in range, no face repeats a
// vertex).
MeshTopology mesh_topology(const TriangleMesh& mesh);

// The report of `mesh` with those counts: counts, zero-area faces, and one warning sentence per
// deliberate decision (e.g. "matching uses the largest of 3 components"). O(V + F).
// analyze_mesh(mesh, mesh_topology(mesh)) equals analyze_mesh(mesh, EdgeGraph::build(mesh))
// (edge_graph.h), field by field and warning by warning.
MeshReport analyze_mesh(const TriangleMesh& mesh, const MeshTopology& topology);

}  // namespace isocorr
