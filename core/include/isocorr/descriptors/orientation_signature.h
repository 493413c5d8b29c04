// Orientation-aware descriptors. At a point x of an oriented surface, the geodesic
// directions towards two landmarks a and b turn one way or the other around the normal; an
// isometry keeps that sense and a reflection reverses it. The signed sine of the angle
// between the distance gradients, sigma_ab(x) = n . (grad d_a x grad d_b) / (|.| |.|), is
// intrinsic and orientation-sensitive, so it separates a map from its mirror image (and the
// front of a torso from its back) where geodesic distances cannot.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "isocorr/mesh/edge_graph.h"
#include "isocorr/geodesics/geodesics.h"
#include "isocorr/mesh/mesh.h"
#include "isocorr/descriptors/orientation.h"

namespace isocorr {

// Tangential gradient of a distance field (a raw geodesic row) at vertex v, by least squares
// over the one- and two-ring, in the plane of the vertex normal. Zero when undefined.
// O(ring size).
Vec3 distance_gradient(const TriangleMesh& mesh, const EdgeGraph& graph, const VertexNormals& normals,
                       std::span<const float> row, std::uint32_t v);

// sigma for every vertex in `at` and every pair (k < m) of `landmark_rows` rows:
// result[i * P + p] with P = K (K - 1) / 2, pairs in lexicographic order. O(|at| K^2).
std::vector<float> orientation_signatures(const TriangleMesh& mesh, const EdgeGraph& graph,
                                          const VertexNormals& normals,
                                          const std::vector<std::span<const float>>& landmark_rows,
                                          std::span<const std::uint32_t> at);

// distance_gradient of one row at every vertex of `at`. O(|at| ring size).
std::vector<Vec3> distance_gradients(const TriangleMesh& mesh, const EdgeGraph& graph, const VertexNormals& normals,
                                     std::span<const float> row, std::span<const std::uint32_t> at);

// orientation_signatures from gradients computed before: gradients[a][i] is landmark a's
// distance gradient at vertex at[i]. O(|at| K^2).
std::vector<float> orientation_signatures_from_gradients(const VertexNormals& normals,
                                                         const std::vector<std::span<const Vec3>>& gradients,
                                                         std::span<const std::uint32_t> at);

}  // namespace isocorr
