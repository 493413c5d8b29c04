// A coarse copy of a dense target for re-assignment onto candidates and adaptive sampling
// (issue 28: a template onto a 200K-vertex scan). Every move of those stages computes one full
// distance row on the target, so their cost grows with the target's vertex count, while the
// map's precision does not: the source's samples and distances are only as fine as the
// source's own mesh. On a target much denser than the source the stages run on a copy of it at
// about the source's density (vertex_clustering.h); each copy vertex is a vertex of the target
// (its group's representative), so the final matches are the target's vertices as they stand.
//
//   if (std::size_t k = coarse_target_vertices(vs, as, vt, at, n)) copy = make_coarse_target(target, k);
//   calibrate_coarse_target(*copy, target_sample_rows, threads);
//   ... the stages on copy->graph (edge paths) from the rows of copy->copy_vertex[v], copy
//   distances divided by target_diameter * copy->scale ...
//   final target vertex of a match: copy->original_vertex[c]
#pragma once

#include <cstdint>
#include <vector>

#include "isocorr/geodesics/geodesics.h"
#include "isocorr/mesh/edge_graph.h"
#include "isocorr/mesh/mesh.h"
#include "isocorr/util/status.h"

namespace isocorr {

// A target at least this many times as dense as the source (vertices per unit area) has its
// re-assignment and adaptive sampling run on a copy at the source's density. Why 2: below it
// the copy would save less than half of each row's cost while its distances (off by up to
// about a cluster's size) change the map; at and above it the copy's spacing is still the
// source's own, whose distances carry errors of that size anyway. Complete pairs of one mesh
// family (equal vertex counts) never reach it; parts cut from a mesh are about as dense as their
// whole (but see kCoarseTargetAbove).
inline constexpr double kCoarseTargetDensityRatio = 2.0;
// Nor for a target of at most this many vertices, for the reason the landmarks' coarse copies
// have the same floor (shape_preparation.h, kLandmarkCoarseAbove): below it a row costs about a
// millisecond (edge paths: TOSCA david's 52K 2.3 ms, the 200K scan 12 ms), the stages take well
// under a second anyway, and a copy would change choices more than it saves. Without it a cut of
// a FAUST body's legs, meshed less densely than the rest, met the density ratio (2.07) against its
// 6890-vertex whole.
inline constexpr std::size_t kCoarseTargetAbove = 30000;
// Nor is a copy made with fewer than this many vertices per sample: adaptive sampling's moves
// and the re-assignment's ~3 N candidates need room between the samples (ten vertices a sample
// at the floor; the 200K scan's copy has about 180).
inline constexpr std::size_t kCoarseTargetVerticesPerSample = 10;

// The vertex count to ask of the copy: round(target_area x source_vertices / source_area), the
// source's density over the target's area, when the target has more than kCoarseTargetAbove
// vertices and at least kCoarseTargetDensityRatio times the source's density, and that count is
// at least kCoarseTargetVerticesPerSample x samples; else 0 (the stages run on the target itself).
// Areas in squared mesh units (the same units for both); a side without area gives 0. O(1).
std::size_t coarse_target_vertices(std::size_t source_vertices, double source_area, std::size_t target_vertices,
                                   double target_area, std::size_t samples);

// The copy and how its vertices relate to the target's.
struct CoarseTarget {
  TriangleMesh mesh;  // the copy (vertex_clustering.h): one vertex per group, at its representative
  EdgeGraph graph;    // of `mesh`; its distances are edge paths (the heat method is not trusted
                      // on clustered triangles), in the target's units
  std::vector<std::uint32_t> original_vertex;  // per copy vertex: the target vertex it stands at
  // Per target vertex: the copy vertex of its group, always one of the copy's largest component
  // (a vertex whose group fell outside it, or that is in no triangle, goes to the nearest such
  // copy vertex in space).
  std::vector<std::uint32_t> copy_vertex;
  // The copy's distances over the target's between the same points (calibrate_coarse_target;
  // 1 before): copy distances divided by it are at the scale of the target's.
  double scale = 1;
  // The copy's rows at the copy vertices of the target's samples, sample order (kept by
  // calibrate_coarse_target: the GA's targets are samples, so the stages start from them).
  GeodesicRows sample_rows;
};

// Clusters `target` into about `vertices` groups (cluster_vertices: the count comes out near it,
// 1.4x on the 200K scan) and builds the copy's graph. kInvalidArgument as cluster_vertices.
// O(V + F) expected, plus O(V_c) per target vertex whose group is outside the copy's largest
// component.
Result<CoarseTarget> make_coarse_target(const TriangleMesh& target, std::size_t vertices);

// Sets copy.scale from the target's rows at its samples (`target_rows`: raw, one row per
// sample, the distances the GA used): the sum over ordered sample pairs (i, l) of the copy's
// edge path from sample i's copy vertex to sample l's, over the sum of the target's distance
// from sample i to the vertex sample l's copy vertex stands at; 1 when either sum is zero. Why:
// edge paths on the copy's coarser, irregular triangles are longer than on a fine regular
// mesh (a tenth on the generated creature) and shorter than on a noisy scan (3% on the 200K
// scan), by a share of the triangles, not of the pair; the stages after the GA must see the
// GA's distances at the GA's scale. O(N (V_c + E_c) log V_c + N^2) on `threads` threads (0:
// one per core); the result does not depend on them. Keeps those copy rows in copy.sample_rows
// (4 N V_c bytes).
void calibrate_coarse_target(CoarseTarget& copy, const GeodesicRows& target_rows, unsigned threads);

}  // namespace isocorr
