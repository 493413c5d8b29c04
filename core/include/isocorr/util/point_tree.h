// A k-d tree over a span of points (nanoflann's, which core links privately: include this from
// core's sources only). The span must outlive the tree.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include <nanoflann.hpp>

#include "isocorr/util/vec3.h"

namespace isocorr {

struct PointCloud {
  std::span<const Vec3> p;
  std::size_t kdtree_get_point_count() const { return p.size(); }
  double kdtree_get_pt(std::size_t i, std::size_t d) const { return p[i][d]; }
  template <class B>
  bool kdtree_get_bbox(B&) const {
    return false;
  }
};

// Build: PointTree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16)); O(V log V).
// Query: tree.knnSearch(point, k, ids, squared_distances); O(log V) for small k.
using PointTree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, PointCloud>, PointCloud, 3, std::uint32_t>;

}  // namespace isocorr
