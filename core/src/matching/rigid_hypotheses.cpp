#include "isocorr/matching/rigid_hypotheses.h"

#include "isocorr/descriptors/rigid_motion.h"
#include "isocorr/util/point_tree.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <utility>

#include "isocorr/matching/anchor_hypotheses.h"
#include "isocorr/util/parallel.h"
#include "isocorr/util/random.h"

namespace isocorr {
namespace {

// Points the whole's triples are taken from: Euclidean farthest point samples of its vertices.
// These values are those of the first check of the idea (0.02, 0.03 and 0.1 of the whole's square
// root of area, with 400 points); cross-validated by subject on generated parts no reported
// figure comes from, each within a flat optimum (docs/algorithm.md, Partial shapes).
constexpr std::size_t kAlignmentPoints = 400;
constexpr std::size_t kTriples = 16;
// In units of the alignment points' spacing: a triple's distances agree within kDistanceTolerance,
// its points lie kMinEdge apart, and a part sample is on the surface within kSurfaceTolerance.
constexpr double kDistanceTolerance = 0.36;
constexpr double kMinEdge = 1.8;
constexpr double kSurfaceTolerance = 0.55;
constexpr double kNormalAgreement = 0.5;  // cosine: within 60 degrees, front still told from back
// A motion is scored on all part samples only when this many of the first kScreenProbes land.
constexpr std::size_t kScreenProbes = 16;
constexpr std::size_t kScreenInliers = 6;
// Bounds for inputs unlike bodies (a sphere makes every triple consistent, a long thin shape a
// huge box): motions screened per part triple, and cells of the surface grid (its cells grow
// beyond half the surface tolerance to stay under it). Bodies stay far below both: 12 000-26 000
// motions a triple and 230 000-360 000 cells on partial_wide's views (a temporary print).
constexpr std::size_t kMaxMotionsPerTriple = 200000;
constexpr double kMaxGridCells = 4e6;

// Where the whole's surface is: a grid over its bounding box (padded by the tolerance), each
// cell holding the vertex nearest its centre and that vertex's distance, so that a probe's
// test is a lookup instead of a tree search (the tree is asked once per cell, at build).
class SurfaceGrid {
 public:
  SurfaceGrid(std::span<const Vec3> v, const PointTree& tree, double cell, double pad) {
    double extent[3];
    for (int d = 0; d < 3; ++d) {
      lo_[d] = std::numeric_limits<double>::infinity();
      double hi = -lo_[d];
      for (const Vec3& p : v) {
        lo_[d] = std::min(lo_[d], p[d]);
        hi = std::max(hi, p[d]);
      }
      lo_[d] -= pad;
      extent[d] = hi + pad - lo_[d];
    }
    const double cells = (extent[0] / cell + 1) * (extent[1] / cell + 1) * (extent[2] / cell + 1);
    if (cells > kMaxGridCells) cell *= std::cbrt(cells / kMaxGridCells);
    cell_ = cell;
    for (int d = 0; d < 3; ++d) size_[d] = static_cast<std::size_t>(std::ceil(extent[d] / cell)) + 1;
    nearest_.resize(size_[0] * size_[1] * size_[2]);
    distance_.resize(nearest_.size());
    for (std::size_t x = 0; x < size_[0]; ++x) {
      for (std::size_t y = 0; y < size_[1]; ++y) {
        for (std::size_t z = 0; z < size_[2]; ++z) {
          const double c[3] = {lo_[0] + (static_cast<double>(x) + 0.5) * cell, lo_[1] + (static_cast<double>(y) + 0.5) * cell,
                               lo_[2] + (static_cast<double>(z) + 0.5) * cell};
          std::uint32_t at = 0;
          double d2 = 0;
          tree.knnSearch(c, 1, &at, &d2);
          const std::size_t k = (x * size_[1] + y) * size_[2] + z;
          nearest_[k] = at;
          distance_[k] = static_cast<float>(std::sqrt(d2));
        }
      }
    }
  }
  // The vertex nearest the centre of x's cell and its distance from that centre; none (distance
  // infinity) outside the grid.
  std::pair<std::uint32_t, double> near(const Eigen::Vector3d& x) const {
    std::size_t k = 0;
    for (int d = 0; d < 3; ++d) {
      const double f = std::floor((x[d] - lo_[d]) / cell_);
      if (!(f >= 0) || f >= static_cast<double>(size_[d])) return {0, std::numeric_limits<double>::infinity()};
      k = k * size_[d] + static_cast<std::size_t>(f);
    }
    return {nearest_[k], distance_[k]};
  }

 private:
  double cell_ = 1;
  double lo_[3] = {0, 0, 0};
  std::size_t size_[3] = {0, 0, 0};
  std::vector<std::uint32_t> nearest_;
  std::vector<float> distance_;
};

struct Motion {
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
  std::size_t inliers = 0;
};

Eigen::Vector3d ev(const Vec3& v) { return {v[0], v[1], v[2]}; }

Motion kabsch(const Eigen::Vector3d* p, const Eigen::Vector3d* q, std::size_t n) {
  const RigidMotion fit = best_rigid_motion(p, q, n);
  Motion m;
  m.r = fit.r;
  m.t = fit.t;
  return m;
}

std::vector<std::uint32_t> euclidean_fps(std::span<const Vec3> v, std::size_t count) {
  std::vector<std::uint32_t> out;
  if (v.empty()) return out;
  std::vector<double> d(v.size(), std::numeric_limits<double>::infinity());
  std::uint32_t next = 0;
  for (std::size_t k = 0; k < std::min(count, v.size()); ++k) {
    out.push_back(next);
    const Vec3 at = v[next];
    double far = -1;
    for (std::uint32_t i = 0; i < v.size(); ++i) {
      d[i] = std::min(d[i], norm(sub(v[i], at)));
      if (d[i] > far) {
        far = d[i];
        next = i;
      }
    }
  }
  return out;
}

}  // namespace

// The grid holds vertex ids of the whole it was built on (not its positions), so a choice
// needs that whole's vertices and normals again, in the same order: checked by their count.
struct RigidMotions::Impl {
  std::size_t part_samples = 0;
  std::size_t whole_vertices = 0;
  double surface = 0;
  std::unique_ptr<SurfaceGrid> grid;
  std::vector<Motion> all;  // most inliers first
};

RigidMotions::RigidMotions() = default;
RigidMotions::~RigidMotions() = default;
RigidMotions::RigidMotions(RigidMotions&&) noexcept = default;
RigidMotions& RigidMotions::operator=(RigidMotions&&) noexcept = default;
bool RigidMotions::empty() const { return !impl_ || impl_->all.empty(); }

RigidMotions search_rigid_motions(const RigidHypothesesInput& in, std::uint64_t seed, unsigned threads) {
  RigidMotions result;
  const std::size_t n = in.part_points.size();
  if (n < 3 || in.part_normals.size() != n || in.part.size() != n || in.whole_vertices.size() != in.whole_normals.size() ||
      in.whole_vertices.size() < 3) {
    return result;
  }
  const std::vector<std::uint32_t> align = euclidean_fps(in.whole_vertices, kAlignmentPoints);
  const std::size_t a_count = align.size();
  std::vector<double> dist(a_count * a_count);
  std::vector<double> nearest(a_count, std::numeric_limits<double>::infinity());
  for (std::size_t i = 0; i < a_count; ++i) {
    for (std::size_t j = 0; j < a_count; ++j) {
      dist[i * a_count + j] = norm(sub(in.whole_vertices[align[i]], in.whole_vertices[align[j]]));
      if (j != i) nearest[i] = std::min(nearest[i], dist[i * a_count + j]);
    }
  }
  std::nth_element(nearest.begin(), nearest.begin() + static_cast<std::ptrdiff_t>(a_count / 2), nearest.end());
  const double unit = nearest[a_count / 2];
  const double tol = kDistanceTolerance * unit, min_edge = kMinEdge * unit;
  result.impl_ = std::make_unique<RigidMotions::Impl>();
  RigidMotions::Impl& m_out = *result.impl_;
  m_out.part_samples = n;
  m_out.whole_vertices = in.whole_vertices.size();
  const PointCloud cloud{in.whole_vertices};
  const PointTree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  // Probes in a fixed shuffled order, so that the screen's first ones are spread.
  std::vector<std::uint32_t> probes(n);
  std::iota(probes.begin(), probes.end(), 0u);
  Rng order_rng(derive_seed(seed, 1));
  for (std::size_t i = n; i > 1; --i) std::swap(probes[i - 1], probes[order_rng.below(static_cast<std::uint32_t>(i))]);
  const double surface = kSurfaceTolerance * unit;
  m_out.surface = surface;
  m_out.grid = std::make_unique<SurfaceGrid>(in.whole_vertices, tree, surface / 2, surface);
  const SurfaceGrid& grid = *m_out.grid;
  const auto inliers = [&](const Motion& m, std::size_t limit) {
    std::size_t hits = 0;
    for (std::size_t k = 0; k < limit; ++k) {
      const std::uint32_t i = probes[k];
      const Eigen::Vector3d x = m.r * ev(in.part_points[i]) + m.t;
      const auto [at, d] = grid.near(x);
      if (!(d < 2 * surface) || (ev(in.whole_vertices[at]) - x).norm() > surface) continue;
      if ((m.r * ev(in.part_normals[i])).dot(ev(in.whole_normals[at])) >= kNormalAgreement) ++hits;
    }
    return hits;
  };
  std::vector<std::vector<Motion>> found(kTriples);
  parallel_for_dynamic(kTriples, threads, 1, [&](std::size_t b, std::size_t e) {
    for (std::size_t trial = b; trial < e; ++trial) {
      Rng rng(derive_seed(seed, 2, trial));
      std::uint32_t tri[3] = {0, 0, 0};
      bool ok = false;
      for (int attempt = 0; attempt < 200 && !ok; ++attempt) {
        for (auto& v : tri) v = rng.below(static_cast<std::uint32_t>(n));
        ok = norm(sub(in.part_points[tri[0]], in.part_points[tri[1]])) >= min_edge &&
             norm(sub(in.part_points[tri[0]], in.part_points[tri[2]])) >= min_edge &&
             norm(sub(in.part_points[tri[1]], in.part_points[tri[2]])) >= min_edge;
      }
      if (!ok) continue;
      const Eigen::Vector3d p[3] = {ev(in.part_points[tri[0]]), ev(in.part_points[tri[1]]), ev(in.part_points[tri[2]])};
      const double dab = (p[0] - p[1]).norm(), dac = (p[0] - p[2]).norm(), dbc = (p[1] - p[2]).norm();
      std::size_t screened = 0;
      for (std::size_t a = 0; a < a_count && screened < kMaxMotionsPerTriple; ++a) {
        for (std::size_t bb = 0; bb < a_count && screened < kMaxMotionsPerTriple; ++bb) {
          if (bb == a || std::abs(dist[a * a_count + bb] - dab) > tol) continue;
          for (std::size_t c = 0; c < a_count; ++c) {
            if (c == a || c == bb || std::abs(dist[a * a_count + c] - dac) > tol ||
                std::abs(dist[bb * a_count + c] - dbc) > tol) {
              continue;
            }
            const Eigen::Vector3d q[3] = {ev(in.whole_vertices[align[a]]), ev(in.whole_vertices[align[bb]]),
                                          ev(in.whole_vertices[align[c]])};
            if (++screened > kMaxMotionsPerTriple) break;
            Motion m = kabsch(p, q, 3);
            if (inliers(m, std::min(kScreenProbes, n)) < kScreenInliers) continue;
            m.inliers = inliers(m, n);
            found[trial].push_back(m);
          }
        }
      }
    }
  });
  std::vector<Motion>& all = m_out.all;
  for (auto& f : found) all.insert(all.end(), f.begin(), f.end());
  std::stable_sort(all.begin(), all.end(), [](const Motion& a, const Motion& b) { return a.inliers > b.inliers; });
  return result;
}

std::vector<BijectionCandidate> rigid_hypotheses(const RigidHypothesesInput& in, const RigidMotions& motions,
                                                 std::size_t count) {
  std::vector<BijectionCandidate> out;
  const std::size_t n = in.part_points.size();
  if (count == 0 || motions.empty() || motions.impl_->part_samples != n || in.part.size() != n ||
      in.part_normals.size() != n || in.whole_points.empty() || motions.impl_->whole_vertices != in.whole_vertices.size() ||
      in.whole_normals.size() != in.whole_vertices.size()) {
    return out;
  }
  const SurfaceGrid& grid = *motions.impl_->grid;
  const double surface = motions.impl_->surface;
  const std::vector<Motion>& all = motions.impl_->all;
  // The whole sample nearest to where each landing part sample goes, per motion kept.
  std::vector<std::vector<std::int64_t>> kept_images;
  for (const Motion& m : all) {
    if (out.size() >= count) break;
    std::vector<std::int64_t> image(n, -1);
    std::vector<std::uint32_t> landing;
    for (std::uint32_t i = 0; i < n; ++i) {
      const Eigen::Vector3d x = m.r * ev(in.part_points[i]) + m.t;
      const auto [at, d] = grid.near(x);
      if (!(d < 2 * surface) || (ev(in.whole_vertices[at]) - x).norm() > surface ||
          (m.r * ev(in.part_normals[i])).dot(ev(in.whole_normals[at])) < kNormalAgreement) {
        continue;
      }
      double best = std::numeric_limits<double>::infinity();
      for (std::size_t j = 0; j < in.whole_points.size(); ++j) {
        const double dj = (ev(in.whole_points[j]) - x).squaredNorm();
        if (dj < best) {
          best = dj;
          image[i] = static_cast<std::int64_t>(j);
        }
      }
      landing.push_back(i);
    }
    if (landing.size() < kAnchors) continue;
    // Distinct from the motions kept: most landing samples go elsewhere.
    bool distinct = true;
    for (const auto& other : kept_images) {
      std::size_t same = 0;
      for (std::uint32_t i : landing) same += other[i] == image[i];
      if (2 * same > landing.size()) distinct = false;
    }
    if (!distinct) continue;
    // kAnchors landing samples spread by the part's geodesic distances.
    BijectionCandidate cand;
    std::vector<std::uint32_t> chosen = {landing[0]};
    while (chosen.size() < kAnchors) {
      double far = -1;
      std::uint32_t next = landing[0];
      for (std::uint32_t i : landing) {
        double d = std::numeric_limits<double>::infinity();
        for (std::uint32_t c : chosen) d = std::min(d, static_cast<double>(in.part.distance(i, c)));
        if (d > far) {
          far = d;
          next = i;
        }
      }
      if (!(far > 0)) break;
      chosen.push_back(next);
    }
    for (std::uint32_t i : chosen) {
      const auto t = static_cast<std::uint32_t>(image[i]);
      bool taken = false;
      for (const SamplePair& q : cand.pairs) taken = taken || q.target == t;
      if (!taken) cand.pairs.push_back({i, t});
    }
    if (cand.pairs.size() < 3) continue;
    cand.d_iso = 1.0 - static_cast<double>(m.inliers) / static_cast<double>(n);
    kept_images.push_back(std::move(image));
    out.push_back(std::move(cand));
  }
  return out;
}

std::vector<BijectionCandidate> rigid_hypotheses(const RigidHypothesesInput& in, std::uint64_t seed,
                                                 std::size_t count, unsigned threads) {
  if (count == 0 || in.whole_points.empty()) return {};
  return rigid_hypotheses(in, search_rigid_motions(in, seed, threads), count);
}

}  // namespace isocorr
