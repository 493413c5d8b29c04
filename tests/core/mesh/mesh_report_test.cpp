// The report from the faces alone: the same counts and sentences as the edge graph's report, on
// closed, holed, split, non-manifold and shuffled meshes, and the counts themselves on tiny
// meshes whose answers are known.
#include "isocorr/mesh/mesh_report.h"

#include <gtest/gtest.h>

#include <vector>

#include "isocorr/mesh/edge_graph.h"
#include "isocorr/mesh/procedural_shapes.h"
#include "test_pairs.h"

namespace isocorr {
namespace {

using testing::tetrahedron;

// A tetrahedron, a lone triangle away from it, an unreferenced vertex between them, and a flat
// (zero-area) face hung on the triangle: four components, holes, a degenerate face.
TriangleMesh scattered() {
  TriangleMesh m = tetrahedron();
  m.positions.insert(m.positions.end(), {{5, 0, 0}, {6, 0, 0}, {5, 1, 0}, {3, 3, 3}, {7, 0, 0}});
  m.triangles.push_back({4, 5, 6});
  m.triangles.push_back({4, 5, 8});  // 4, 5, 8 on one line
  return m;
}

// An icosphere with four faces removed: a hole.
TriangleMesh holed_sphere() {
  TriangleMesh m = icosphere(3);
  m.triangles.erase(m.triangles.begin() + 10, m.triangles.begin() + 14);
  return m;
}

void expect_same_report(const TriangleMesh& m) {
  const EdgeGraph g = EdgeGraph::build(m);
  const MeshReport want = analyze_mesh(m, g);
  const MeshReport got = analyze_mesh(m, mesh_topology(m));
  EXPECT_EQ(got.n_vertices, want.n_vertices);
  EXPECT_EQ(got.n_faces, want.n_faces);
  EXPECT_EQ(got.n_components, want.n_components);
  EXPECT_EQ(got.largest_component_size, want.largest_component_size);
  EXPECT_EQ(got.unreferenced_vertices, want.unreferenced_vertices);
  EXPECT_EQ(got.boundary_edges, want.boundary_edges);
  EXPECT_EQ(got.nonmanifold_edges, want.nonmanifold_edges);
  EXPECT_EQ(got.zero_area_faces, want.zero_area_faces);
  EXPECT_EQ(got.warnings, want.warnings);
}

TEST(MeshReport, ATetrahedronIsOneClosedComponent) {
  const MeshTopology t = mesh_topology(tetrahedron());
  EXPECT_EQ(t.n_components, 1u);
  EXPECT_EQ(t.largest_component_size, 4u);
  EXPECT_EQ(t.unreferenced_vertices, 0u);
  EXPECT_EQ(t.boundary_edges, 0u);
  EXPECT_EQ(t.nonmanifold_edges, 0u);
}

TEST(MeshReport, ALoneVertexIsAComponentOfItsOwn) {
  const MeshTopology t = mesh_topology(scattered());
  EXPECT_EQ(t.n_components, 3u);  // the tetrahedron, the triangles 4-5-6-8, vertex 7
  EXPECT_EQ(t.largest_component_size, 4u);
  EXPECT_EQ(t.unreferenced_vertices, 1u);
  EXPECT_EQ(t.boundary_edges, 4u);  // 4-6, 5-6, 4-8, 5-8 (4-5 has two faces)
  EXPECT_EQ(t.nonmanifold_edges, 0u);
}

TEST(MeshReport, AnEdgeOfThreeFacesIsNonManifold) {
  TriangleMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}};
  m.triangles = {{0, 1, 2}, {0, 1, 3}, {0, 1, 4}};
  const MeshTopology t = mesh_topology(m);
  EXPECT_EQ(t.nonmanifold_edges, 1u);
  EXPECT_EQ(t.boundary_edges, 6u);
  expect_same_report(m);
}

TEST(MeshReport, FacesAloneSayWhatTheEdgeGraphSays) {
  expect_same_report(tetrahedron());
  expect_same_report(scattered());
  expect_same_report(holed_sphere());
  expect_same_report(torus(2.0, 0.5, 24, 12));
  const TriangleMesh creature = make_creature({.subdivisions = 3});
  expect_same_report(creature);
  // Shuffled ids (the edge graph then keeps a search order; the counts must not care).
  expect_same_report(permute_vertices(creature, 5).mesh);
  expect_same_report(permute_vertices(holed_sphere(), 9).mesh);
}

TEST(MeshReport, AMeshWithoutFacesHasOneComponentPerVertex) {
  TriangleMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}};
  const MeshTopology t = mesh_topology(m);
  EXPECT_EQ(t.n_components, 2u);
  EXPECT_EQ(t.largest_component_size, 1u);
  EXPECT_EQ(t.unreferenced_vertices, 2u);
  expect_same_report(m);
}

}  // namespace
}  // namespace isocorr
