// Geodesic-disk area profiles: an intrinsic, fine-scale point descriptor.
//
// The area of the geodesic disk of radius r around a point is unchanged by isometric
// deformation and, through A(r) ~ pi r^2 (1 - K r^2 / 12), measures the Gaussian curvature
// gathered around the point. Distances among sparse samples cannot tell the front of a torso
// from its back (a 180-degree turn about the body axis keeps orientation and almost every
// distance); a face, a heel or a chest changes the disk areas, so these profiles can.
#pragma once

#include <span>
#include <vector>

#include "isocorr/geodesics/geodesics.h"
#include "isocorr/mesh/mesh.h"

namespace isocorr {

// Radii of the profile, as fractions of the reference diameter.
inline constexpr double kDiskProfileRadii[] = {0.04, 0.07, 0.1, 0.15};

// Barycentric vertex areas (a third of each incident triangle's area), mesh units squared. O(F).
std::vector<double> barycentric_vertex_areas(const TriangleMesh& mesh);

// For each row r of `rows` and each radius k: area of the vertices with row distance below
// kDiskProfileRadii[k] * diameter, divided by pi (kDiskProfileRadii[k] * diameter)^2
// (dimensionless; ~1 on a plane). Row-major, rows.n_rows() x size(kDiskProfileRadii). The
// rows are split over up to `threads` threads (0: one per core; the same values). O(rows V).
std::vector<float> disk_area_profiles(std::span<const double> vertex_areas, const GeodesicRows& rows,
                                      double diameter, unsigned threads = 1);

// Mean over matches i of the mean over radii of |a(i, k) - b(i, k)|: how unlike the matched
// points' profiles are (0: alike). a and b hold one profile per match, in match order.
double disk_profile_mismatch(std::span<const float> a, std::span<const float> b);

}  // namespace isocorr
