#include "isocorr/geodesics/heat_geodesics.h"

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <numeric>
#include <vector>

#include "isocorr/geodesics/geodesics.h"
#include "isocorr/util/bulk_allocator.h"
#include "isocorr/util/parallel.h"
#include "heat_passes.h"

namespace isocorr {
namespace {

using SparseMatrix = Eigen::SparseMatrix<double>;

// Eigen's AMD ordering for a matrix whose pattern is already symmetric. SimplicialLDLT hands
// its ordering the full matrix of the triangle it was given, columns sorted; Eigen's
// AMDOrdering would first form that matrix plus its transpose, whose pattern is the same (its
// values are ignored), at more cost than the ordering itself. The ordering is the same.
struct SymmetricPatternAmd {
  using PermutationType = Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int>;
  void operator()(const SparseMatrix& symmetric, PermutationType& perm) const {
    SparseMatrix work = symmetric;  // the ordering uses its argument as workspace
    Eigen::internal::minimum_degree_ordering(work, perm);
  }
};

// L D L^T of a symmetric positive definite matrix in a fill-reducing vertex order (A = P^T L D
// L^T P), kept as plain arrays so that one pass over L serves a block of right-hand sides.
// Columns are grouped into supernodes: runs of consecutive columns j, j + 1, .. where each
// column's rows are the next column and that column's rows. A supernode keeps its rows below
// its last column once (`pattern`); its columns' rows inside it are implicit. The passes then
// stream the values and a third of the row indices (TOSCA david: 1.30 M entries, 0.38 M kept
// rows), in the same order of operations as column by column.
struct LdltFactor {
  std::vector<std::int32_t> start;  // column j of L: values start[j] .. start[j + 1] - 1, by row
  std::vector<float, BulkAllocator<float>> value;  // float: the passes stream L
  std::vector<double> inv_diag;     // 1 / D
  std::vector<std::int32_t> first;          // supernode s: columns first[s] .. first[s + 1] - 1
  std::vector<std::int32_t> pattern_start;  // its rows below them: pattern[pattern_start[s] ..]
  std::vector<std::int32_t> pattern;
  std::vector<std::int32_t> super_of;       // supernode of each column
  // parent[j]: column j's parent in the elimination tree (its first row below the diagonal),
  // -1 for a root. The forward pass only changes x at the ancestors of its nonzero entries.
  std::vector<std::int32_t> parent;
  // The passes on two threads (split_tree()): disjoint subtrees of the elimination tree in two
  // parts, each part's columns ascending, and the columns above them (`top`, ascending). Column
  // j's entries below tail[j] have rows in its own part, the others rows in `top` (rows ascend
  // and a subtree's columns come before its ancestors). `top_pass`: the columns with entries in
  // `top` rows, ascending.
  std::array<std::vector<std::int32_t>, 2> part;
  std::vector<std::int32_t> top, top_pass, tail;

  // Copies the factor out of Eigen's solver (its own order; the permutation is kept by the
  // caller, shared by the two systems). `same_pattern`: a factor from the same analysis, whose
  // tree split is taken over when the columns and rows are indeed the same.
  template <class Solver>
  static LdltFactor from(const Solver& solver, const LdltFactor* same_pattern = nullptr) {
    LdltFactor f;
    const SparseMatrix& l = solver.matrixL().nestedExpression();
    const auto n = static_cast<std::size_t>(l.cols());
    // Eigen's LDLT keeps L compressed and without its unit diagonal: its arrays are read in
    // place. Otherwise the entries below the diagonal are copied out first.
    std::vector<std::int32_t> copied;
    const int* rows = nullptr;
    const auto nnz = static_cast<std::size_t>(l.nonZeros());
    bool in_place = l.isCompressed();
    for (std::size_t j = 0; in_place && j < n; ++j) {
      const int first = l.outerIndexPtr()[j];
      in_place = first == l.outerIndexPtr()[j + 1] || l.innerIndexPtr()[first] > static_cast<int>(j);
    }
    if (in_place) {
      f.start.assign(l.outerIndexPtr(), l.outerIndexPtr() + n + 1);
      rows = l.innerIndexPtr();
      f.value.resize(nnz);
      const double* v = l.valuePtr();
      for (std::size_t p = 0; p < nnz; ++p) f.value[p] = static_cast<float>(v[p]);
    } else {
      f.start.assign(n + 1, 0);
      copied.reserve(nnz);
      f.value.reserve(nnz);
      for (Eigen::Index j = 0; j < l.outerSize(); ++j) {
        for (SparseMatrix::InnerIterator it(l, j); it; ++it) {
          if (it.row() <= j) continue;  // unit diagonal, implicit
          copied.push_back(static_cast<std::int32_t>(it.row()));
          f.value.push_back(static_cast<float>(it.value()));
        }
        f.start[static_cast<std::size_t>(j) + 1] = static_cast<std::int32_t>(copied.size());
      }
      rows = copied.data();
    }
    const auto count = [&](std::size_t j) { return f.start[j + 1] - f.start[j]; };
    f.parent.assign(n, -1);
    for (std::size_t j = 0; j < n; ++j) {
      if (count(j) > 0) f.parent[j] = rows[static_cast<std::size_t>(f.start[j])];
    }
    // Column j + 1 joins j's supernode when it is j's parent and holds all of j's other rows
    // (rows(j) minus the parent lie in rows(parent) for any Cholesky factor; equal counts
    // make them equal, checked entry by entry).
    const auto joins = [&](std::size_t j) {
      if (f.parent[j] != static_cast<std::int32_t>(j + 1) || count(j) != count(j + 1) + 1) return false;
      return std::equal(rows + f.start[j] + 1, rows + f.start[j + 1], rows + f.start[j + 1]);
    };
    f.super_of.resize(n);
    f.pattern_start.push_back(0);
    for (std::size_t j = 0; j < n;) {
      std::size_t e = j + 1;
      while (e < n && joins(e - 1)) ++e;
      const auto s = static_cast<std::int32_t>(f.first.size());
      f.first.push_back(static_cast<std::int32_t>(j));
      for (std::size_t c = j; c < e; ++c) f.super_of[c] = s;
      f.pattern.insert(f.pattern.end(), rows + f.start[e - 1], rows + f.start[e]);
      f.pattern_start.push_back(static_cast<std::int32_t>(f.pattern.size()));
      j = e;
    }
    f.first.push_back(static_cast<std::int32_t>(n));
    const Eigen::VectorXd d = solver.vectorD();  // a copy: vectorD() returns by value
    f.inv_diag.resize(n);
    for (std::size_t j = 0; j < n; ++j) f.inv_diag[j] = 1.0 / d[static_cast<Eigen::Index>(j)];
    if (same_pattern && same_pattern->start == f.start && same_pattern->first == f.first &&
        same_pattern->pattern == f.pattern) {
      f.part = same_pattern->part;
      f.top = same_pattern->top;
      f.top_pass = same_pattern->top_pass;
      f.tail = same_pattern->tail;
    } else {
      f.split_tree();
    }
    return f;
  }

  std::int32_t count(std::size_t j) const { return start[j + 1] - start[j]; }

  // Splits the elimination tree for solve(): moves roots of the heaviest subtrees (work: a
  // column's entries + 1) into `top`, the remaining subtrees packed into the two parts largest
  // first, and keeps the split with the least top + heavier part. O(n + pops x frontier log
  // frontier); pops stop where no later split can be better.
  void split_tree() {
    const std::size_t n = inv_diag.size();
    std::vector<std::int64_t> weight(n);
    for (std::size_t j = 0; j < n; ++j) weight[j] = count(j) + 1;
    std::vector<std::int32_t> child_start(n + 1, 0), children(n);
    std::vector<std::int32_t> frontier;
    for (std::size_t j = 0; j < n; ++j) {
      if (parent[j] >= 0) {
        weight[static_cast<std::size_t>(parent[j])] += weight[j];
        ++child_start[static_cast<std::size_t>(parent[j]) + 1];
      } else {
        frontier.push_back(static_cast<std::int32_t>(j));
      }
    }
    for (std::size_t j = 0; j < n; ++j) child_start[j + 1] += child_start[j];
    {
      std::vector<std::int32_t> fill(child_start.begin(), child_start.end() - 1);
      for (std::size_t j = 0; j < n; ++j) {
        if (parent[j] >= 0) children[static_cast<std::size_t>(fill[static_cast<std::size_t>(parent[j])]++)] = static_cast<std::int32_t>(j);
      }
    }
    // Longest part when the frontier's subtrees are packed largest first (ties: lower column).
    const auto heavier_first = [&](std::int32_t a, std::int32_t b) {
      const auto wa = weight[static_cast<std::size_t>(a)], wb = weight[static_cast<std::size_t>(b)];
      return wa != wb ? wa > wb : a < b;
    };
    std::vector<std::int32_t> bin_of;
    const auto pack = [&](std::vector<std::int32_t>& roots) {
      std::sort(roots.begin(), roots.end(), heavier_first);
      std::int64_t load[2] = {0, 0};
      bin_of.assign(roots.size(), 0);
      for (std::size_t r = 0; r < roots.size(); ++r) {
        const int b = load[1] < load[0] ? 1 : 0;
        bin_of[r] = b;
        load[b] += weight[static_cast<std::size_t>(roots[r])];
      }
      return std::max(load[0], load[1]);
    };
    std::int64_t top_weight = 0;
    std::int64_t best = pack(frontier);
    std::vector<std::int32_t> best_frontier = frontier;
    std::size_t best_pops = 0;
    std::vector<std::int32_t> popped;
    // A split costs at least top + (total - top) / 2: pops stop once that reaches the best.
    const std::int64_t total = std::accumulate(frontier.begin(), frontier.end(), std::int64_t{0},
                                               [&](std::int64_t a, std::int32_t r) { return a + weight[static_cast<std::size_t>(r)]; });
    while (!frontier.empty() && total + top_weight < 2 * best) {
      // frontier is sorted heaviest first by pack().
      const std::int32_t r = frontier.front();
      frontier.erase(frontier.begin());
      popped.push_back(r);
      top_weight += count(static_cast<std::size_t>(r)) + 1;
      frontier.insert(frontier.end(), children.begin() + child_start[static_cast<std::size_t>(r)],
                      children.begin() + child_start[static_cast<std::size_t>(r) + 1]);
      const std::int64_t cost = top_weight + pack(frontier);
      if (cost < best) {
        best = cost;
        best_frontier = frontier;
        best_pops = popped.size();
      }
    }
    // Labels: -1 top, else the part; root_of: the frontier subtree's root.
    std::vector<std::int32_t> label(n, -1), root_of(n, -1);
    pack(best_frontier);
    for (std::size_t r = 0; r < best_frontier.size(); ++r) {
      const auto c = static_cast<std::size_t>(best_frontier[r]);
      label[c] = bin_of[r];
      root_of[c] = best_frontier[r];
    }
    std::vector<std::uint8_t> is_top(n, 0);
    for (std::size_t k = 0; k < best_pops; ++k) is_top[static_cast<std::size_t>(popped[k])] = 1;
    for (std::size_t j = n; j-- > 0;) {
      if (is_top[j] || root_of[j] >= 0) continue;
      const auto p = static_cast<std::size_t>(parent[j]);  // not a root: roots are top or frontier
      label[j] = label[p];
      root_of[j] = root_of[p];
    }
    tail.assign(n, 0);
    part[0].clear();
    part[1].clear();
    top.clear();
    top_pass.clear();
    for (std::size_t j = 0; j < n; ++j) {
      if (label[j] < 0) {
        top.push_back(static_cast<std::int32_t>(j));
        if (count(j) > 0) top_pass.push_back(static_cast<std::int32_t>(j));
        continue;
      }
      part[static_cast<std::size_t>(label[j])].push_back(static_cast<std::int32_t>(j));
      // Entries with rows up to the subtree's root: the implicit rows inside the supernode,
      // then the supernode's pattern (both ascending).
      const auto root = root_of[j];
      const auto s = static_cast<std::size_t>(super_of[j]);
      const std::int32_t inside = first[s + 1] - static_cast<std::int32_t>(j) - 1;
      const std::int32_t inside_own = std::min(inside, root - static_cast<std::int32_t>(j));
      std::int32_t own = inside_own;
      if (inside_own == inside) {
        own += static_cast<std::int32_t>(std::upper_bound(pattern.begin() + pattern_start[s], pattern.begin() + pattern_start[s + 1], root) -
                                         (pattern.begin() + pattern_start[s]));
      }
      tail[j] = own;
      if (own < count(j)) top_pass.push_back(static_cast<std::int32_t>(j));
    }
  }

  // Columns whose x the forward pass can change when the right-hand side is nonzero only at
  // `nonzero` (factor order): their ancestors in the elimination tree, ascending. O(their count
  // log).
  std::vector<std::int32_t> reach(std::span<const std::uint32_t> nonzero) const {
    std::vector<std::int32_t> out;
    for (std::uint32_t c : nonzero) {
      for (auto j = static_cast<std::int32_t>(c); j >= 0; j = parent[static_cast<std::size_t>(j)]) out.push_back(j);
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  }

  // Solves A X = B in place for K right-hand sides: x is n x K, row-major, in the factor's
  // order. Two passes over L whatever K is. `columns` (optional, ascending): the forward pass
  // visits only these, which must hold every column where x can become nonzero (reach() of
  // B's nonzero rows); the others hold +0 and would leave x exactly as it is.
  // The two parts of the tree (split_tree()) run on up to `threads` threads (0: all cores): each
  // x entry sees the same operations in the same order as in a column-by-column pass (an
  // entry's updates come from its descendants, ascending forward, its ancestors backward), so
  // the result is the same bit for bit on any number of threads.
  template <int K>
  void solve(double* x, std::span<const std::int32_t> columns = {}, unsigned threads = 1) const {
    const std::size_t n = inv_diag.size();
    const bool split = threads != 1;  // one thread: column by column, without the second visit
    const heat_passes::Columns l{start.data(), value.data(), first.data(), pattern_start.data(), pattern.data(), super_of.data()};
    static const heat_passes::ForwardPass forward = heat_passes::forward_pass<K>();
    static const heat_passes::BackwardPass backward = heat_passes::backward_pass<K>();
    if (!columns.empty()) {
      forward(l, x, columns.data(), columns.size(), nullptr, nullptr);
    } else if (!split) {
      forward(l, x, nullptr, n, nullptr, nullptr);
    } else {
      // Each part's own rows, then every update of a top row in column order.
      parallel_for(2, threads, [&](std::size_t b, std::size_t e) {
        for (std::size_t p = b; p < e; ++p) forward(l, x, part[p].data(), part[p].size(), nullptr, tail.data());
      });
      forward(l, x, top_pass.data(), top_pass.size(), tail.data(), nullptr);
    }
    for (std::size_t j = 0; j < n; ++j) {
      for (int r = 0; r < K; ++r) x[j * K + r] *= inv_diag[j];
    }
    // Columns last to first: the top, then each part (reading the top's final x).
    if (!split) {
      backward(l, x, nullptr, n);
      return;
    }
    backward(l, x, top.data(), top.size());
    parallel_for(2, threads, [&](std::size_t b, std::size_t e) {
      for (std::size_t p = b; p < e; ++p) backward(l, x, part[p].data(), part[p].size());
    });
  }

  std::size_t bytes() const {
    return (start.size() + first.size() + pattern_start.size() + pattern.size() + super_of.size() + parent.size() +
            part[0].size() + part[1].size() + top.size() + top_pass.size() + tail.size()) *
               sizeof(std::int32_t) +
           value.size() * sizeof(float) + inv_diag.size() * sizeof(double);
  }
};

// Cotangent of the angle between a and b, clamped so that needle triangles cannot blow up.
double cotangent(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double s = a.cross(b).norm();
  const double c = a.dot(b);
  if (s <= 1e-300) return 0.0;
  return std::clamp(c / s, -1e5, 1e5);
}

}  // namespace

struct HeatGeodesics::Impl {
  std::size_t n = 0;
  std::vector<std::uint32_t> order;  // order[v]: position of vertex v in the factors' order
  // Faces of positive area, corners in the factors' order, and per corner c: the vector whose
  // dot product with the heat gives the face's gradient (n x the edge opposite c), and the
  // vector whose dot product with the unit field gives c's share of the divergence.
  // Float: 72 bytes a face, precise far beyond what the heat method resolves.
  std::vector<std::array<std::uint32_t, 3>> faces;
  std::vector<std::array<float, 9>> gradient, divergence;
  LdltFactor heat, poisson;
  // A lone source's divergence on two threads, along the factors' tree split (no face joins
  // the two parts: an edge joins a column to an ancestor or a descendant): side[c] of each
  // column (0, 1: its part; 2: the top); part_faces[p], the faces with a corner in part p, and
  // top_faces, those with a corner in the top, each ascending. Every corner then receives its
  // shares in face order, as in one pass over all faces.
  std::vector<std::uint8_t> side;
  std::array<std::vector<std::uint32_t>, 2> part_faces;
  std::vector<std::uint32_t> top_faces;

  template <int K>
  void block(const EdgeGraph& graph, std::span<const std::uint32_t> sources, std::span<const std::span<float>> out,
             std::vector<double, BulkAllocator<double>>& x, std::vector<double, BulkAllocator<double>>& div,
             unsigned threads) const;
};

HeatGeodesics::HeatGeodesics() : impl_(std::make_unique<Impl>()) {}
HeatGeodesics::~HeatGeodesics() = default;

Result<std::shared_ptr<const HeatGeodesics>> HeatGeodesics::build(const TriangleMesh& mesh, double time_factor) {
  std::shared_ptr<HeatGeodesics> out(new HeatGeodesics());
  Impl& m = *out->impl_;
  const std::size_t n = mesh.n_vertices();
  m.n = n;
  std::vector<Eigen::Vector3d> positions;
  positions.reserve(n);
  for (const Vec3& p : mesh.positions) positions.emplace_back(p[0], p[1], p[2]);
  std::vector<double> mass(n, 0.0);
  std::vector<std::array<double, 3>> cot(mesh.triangles.size());
  std::vector<Eigen::Vector3d> normal(mesh.triangles.size());
  std::vector<double> double_area(mesh.triangles.size());
  double edge_sum = 0;
  std::size_t edge_count = 0;
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const Triangle& t = mesh.triangles[f];
    const Eigen::Vector3d& p0 = positions[t[0]];
    const Eigen::Vector3d& p1 = positions[t[1]];
    const Eigen::Vector3d& p2 = positions[t[2]];
    const Eigen::Vector3d nrm = (p1 - p0).cross(p2 - p0);
    const double a2 = nrm.norm();
    double_area[f] = a2;
    normal[f] = a2 > 0 ? Eigen::Vector3d(nrm / a2) : Eigen::Vector3d::Zero();
    cot[f] = {cotangent(p1 - p0, p2 - p0), cotangent(p2 - p1, p0 - p1), cotangent(p0 - p2, p1 - p2)};
    for (std::uint32_t v : t) mass[v] += a2 / 6.0;
    edge_sum += (p1 - p0).norm() + (p2 - p1).norm() + (p0 - p2).norm();
    edge_count += 3;
  }
  const double h = edge_count ? edge_sum / static_cast<double>(edge_count) : 0.0;
  if (!(h > 0)) return invalid_argument("heat geodesics: the mesh has no edges of positive length");
  // Isolated vertices (in no face) get a tiny mass so that both systems stay definite.
  double mean_mass = 0;
  for (double x : mass) mean_mass += x;
  mean_mass /= static_cast<double>(std::max<std::size_t>(1, n));
  for (double& x : mass) x = std::max(x, 1e-9 * mean_mass);
  const double t = time_factor * h * h;

  // Both systems' lower triangles on one pattern (the diagonal and every edge, column = the
  // lower id), assembled in place: one ordering and symbolic analysis serve both
  // factorisations. The heat system is M + t K+, K+ the cotangent stiffness with its negative
  // edge weights set to zero; the Poisson system K + eps M (K is singular: constants; a small
  // multiple of M makes it definite without visible bias).
  // The pattern by column (the lower id), rows ascending and unique: the diagonal, then each
  // face side once per face, bucketed by column and sorted within (a few rows each).
  std::vector<int> column_start(n + 1, 0), column_rows;
  for (std::uint32_t v = 0; v < n; ++v) ++column_start[v + 1];
  for (const Triangle& tri : mesh.triangles) {
    for (std::size_t c = 0; c < 3; ++c) {
      const std::uint32_t a = tri[c], b = tri[(c + 1) % 3];
      if (a != b) ++column_start[std::min(a, b) + 1];
    }
  }
  for (std::size_t v = 0; v < n; ++v) column_start[v + 1] += column_start[v];
  column_rows.resize(static_cast<std::size_t>(column_start[n]));
  {
    std::vector<int> fill(column_start.begin(), column_start.end() - 1);
    for (std::uint32_t v = 0; v < n; ++v) column_rows[static_cast<std::size_t>(fill[v]++)] = static_cast<int>(v);
    for (const Triangle& tri : mesh.triangles) {
      for (std::size_t c = 0; c < 3; ++c) {
        const std::uint32_t a = tri[c], b = tri[(c + 1) % 3];
        if (a != b) column_rows[static_cast<std::size_t>(fill[std::min(a, b)]++)] = static_cast<int>(std::max(a, b));
      }
    }
  }
  const auto size = static_cast<Eigen::Index>(n);
  SparseMatrix heat_matrix(size, size), poisson_matrix(size, size);
  {
    // Sort and deduplicate each column in place, compacting the columns to the front.
    std::size_t kept = 0;
    int begin = 0;
    for (std::size_t v = 0; v < n; ++v) {
      const int end = column_start[v + 1];
      std::sort(column_rows.begin() + begin, column_rows.begin() + end);
      const std::size_t first_kept = kept;
      for (int p = begin; p < end; ++p) {
        const int r = column_rows[static_cast<std::size_t>(p)];
        if (kept == first_kept || column_rows[kept - 1] != r) column_rows[kept++] = r;
      }
      begin = end;
      column_start[v + 1] = static_cast<int>(kept);
    }
    column_rows.resize(kept);
  }
  for (SparseMatrix* a : {&heat_matrix, &poisson_matrix}) {
    a->makeCompressed();
    a->resizeNonZeros(static_cast<Eigen::Index>(column_rows.size()));
    std::copy(column_start.begin(), column_start.end(), a->outerIndexPtr());
    std::copy(column_rows.begin(), column_rows.end(), a->innerIndexPtr());
    std::fill(a->valuePtr(), a->valuePtr() + column_rows.size(), 0.0);
  }
  column_start = {};
  column_rows = {};
  // Entry (row, column) of the lower triangle: a binary search in the column's rows.
  const int* outer = heat_matrix.outerIndexPtr();
  const int* inner = heat_matrix.innerIndexPtr();
  const auto entry = [&](std::uint32_t row, std::uint32_t col) {
    const int* first = inner + outer[col];
    return static_cast<std::size_t>(std::lower_bound(first, inner + outer[col + 1], static_cast<int>(row)) - inner);
  };
  double* heat = heat_matrix.valuePtr();
  double* poisson = poisson_matrix.valuePtr();
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const Triangle& tri = mesh.triangles[f];
    // The edge opposite corner c joins corners c+1 and c+2; its weight is cot(angle at c) / 2.
    for (std::size_t c = 0; c < 3; ++c) {
      const std::uint32_t i = tri[(c + 1) % 3], j = tri[(c + 2) % 3];
      if (i == j) continue;
      const double w = 0.5 * cot[f][c], w_heat = t * std::max(w, 0.0);
      const std::size_t off = entry(std::max(i, j), std::min(i, j)), ii = entry(i, i), jj = entry(j, j);
      poisson[off] -= w;
      poisson[ii] += w;
      poisson[jj] += w;
      heat[off] -= w_heat;
      heat[ii] += w_heat;
      heat[jj] += w_heat;
    }
  }
  for (std::uint32_t v = 0; v < n; ++v) {
    const std::size_t vv = entry(v, v);
    heat[vv] += mass[v];
    poisson[vv] += 1e-8 * mass[v] / t;
  }
  {
    Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower, SymmetricPatternAmd> ldlt;
    ldlt.analyzePattern(heat_matrix);
    {
      // The factor's storage, allocated by the analysis and written by the factorisations: on
      // huge pages, a few faults instead of thousands (bulk_allocator.h).
      const SparseMatrix& l = ldlt.matrixL().nestedExpression();
      advise_huge_pages(const_cast<double*>(l.valuePtr()), static_cast<std::size_t>(l.nonZeros()) * sizeof(double));
      advise_huge_pages(const_cast<int*>(l.innerIndexPtr()), static_cast<std::size_t>(l.nonZeros()) * sizeof(int));
    }
    ldlt.factorize(heat_matrix);
    if (ldlt.info() != Eigen::Success) return invalid_argument("heat geodesics: the heat system cannot be factored");
    m.heat = LdltFactor::from(ldlt);
    ldlt.factorize(poisson_matrix);
    if (ldlt.info() != Eigen::Success) return invalid_argument("heat geodesics: the Poisson system cannot be factored");
    m.poisson = LdltFactor::from(ldlt, &m.heat);
    const auto& p = ldlt.permutationP().indices();
    m.order.resize(n);
    for (std::size_t v = 0; v < n; ++v) m.order[v] = static_cast<std::uint32_t>(p[static_cast<Eigen::Index>(v)]);
  }
  m.faces.reserve(mesh.triangles.size());
  m.gradient.reserve(mesh.triangles.size());
  m.divergence.reserve(mesh.triangles.size());
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    if (double_area[f] <= 0) continue;
    const Triangle& tri = mesh.triangles[f];
    std::array<std::uint32_t, 3> corners{};
    std::array<float, 9> g{}, d{};
    for (std::size_t c = 0; c < 3; ++c) {
      const std::size_t c1 = (c + 1) % 3, c2 = (c + 2) % 3;
      corners[c] = m.order[tri[c]];
      const Eigen::Vector3d gc = normal[f].cross(positions[tri[c2]] - positions[tri[c1]]);
      const Eigen::Vector3d dc = 0.5 * (cot[f][c2] * (positions[tri[c1]] - positions[tri[c]]) +
                                        cot[f][c1] * (positions[tri[c2]] - positions[tri[c]]));
      for (std::size_t a = 0; a < 3; ++a) {
        g[3 * c + a] = static_cast<float>(gc[static_cast<Eigen::Index>(a)]);
        d[3 * c + a] = static_cast<float>(dc[static_cast<Eigen::Index>(a)]);
      }
    }
    m.faces.push_back(corners);
    m.gradient.push_back(g);
    m.divergence.push_back(d);
  }
  if (!m.poisson.part[0].empty() && !m.poisson.part[1].empty()) {
    m.side.assign(n, 2);
    for (std::uint8_t p = 0; p < 2; ++p) {
      for (std::int32_t c : m.poisson.part[p]) m.side[static_cast<std::size_t>(c)] = p;
    }
    for (std::size_t f = 0; f < m.faces.size(); ++f) {
      bool in[3] = {false, false, false};
      for (std::uint32_t c : m.faces[f]) in[m.side[c]] = true;
      for (std::size_t p = 0; p < 2; ++p) {
        if (in[p]) m.part_faces[p].push_back(static_cast<std::uint32_t>(f));
      }
      if (in[2]) m.top_faces.push_back(static_cast<std::uint32_t>(f));
    }
  }
  return std::shared_ptr<const HeatGeodesics>(std::move(out));
}

template <int K>
void HeatGeodesics::Impl::block(const EdgeGraph& graph, std::span<const std::uint32_t> sources,
                                std::span<const std::span<float>> out, std::vector<double, BulkAllocator<double>>& x,
                                std::vector<double, BulkAllocator<double>>& div, unsigned threads) const {
  const std::size_t k = sources.size();  // <= K; the other columns solve for zero
  x.assign(n * K, 0.0);
  std::uint32_t at[K];
  for (std::size_t r = 0; r < k; ++r) {
    at[r] = order[sources[r]];
    x[at[r] * K + r] = 1.0;
  }
  // The right-hand side is nonzero at the sources only: the forward pass walks their paths to
  // the elimination tree's root (a few percent of the factor), with the same result.
  heat.solve<K>(x.data(), heat.reach(std::span<const std::uint32_t>(at, k)), threads);
  // Divergence of X = -grad u / |grad u|, face by face; a lone source's on two threads, each
  // part's corners from their faces, then the top's (the shares of other corners are dropped).
  div.assign(n * K, 0.0);
  static const heat_passes::DivergencePass add_divergence = heat_passes::divergence_pass<K>();
  static_assert(sizeof(faces[0]) == 3 * sizeof(std::uint32_t) && sizeof(gradient[0]) == 9 * sizeof(float));
  const heat_passes::Faces geometry{reinterpret_cast<const std::uint32_t*>(faces.data()),
                                    reinterpret_cast<const float*>(gradient.data()),
                                    reinterpret_cast<const float*>(divergence.data())};
  const bool split = K == 1 && threads != 1 && !side.empty();
  if (split) {
    parallel_for(2, threads, [&](std::size_t b, std::size_t e) {
      for (std::size_t p = b; p < e; ++p) {
        add_divergence(geometry, x.data(), div.data(), part_faces[p].data(), part_faces[p].size(), side.data(),
                       static_cast<std::uint8_t>(p));
      }
    });
    add_divergence(geometry, x.data(), div.data(), top_faces.data(), top_faces.size(), side.data(), 2);
  } else {
    add_divergence(geometry, x.data(), div.data(), nullptr, faces.size(), nullptr, 0);
  }
  // K phi = -div (K = -Laplacian), then shift so that the source is at 0 (each vertex's K
  // values read once: they share a cache line).
  for (double& v : div) v = -v;
  poisson.solve<K>(div.data(), {}, threads);
  const auto& labels = graph.component_labels();
  double base[K];
  std::uint32_t own[K];
  float* row[K];
  for (std::size_t r = 0; r < k; ++r) {
    base[r] = div[order[sources[r]] * K + r];
    own[r] = labels.empty() ? 0 : labels[sources[r]];
    row[r] = out[r].data();
  }
  const auto write = [&](std::size_t first, std::size_t last) {
    for (std::size_t v = first; v < last; ++v) {
      const double* phi = div.data() + std::size_t{order[v]} * K;
      for (std::size_t r = 0; r < k; ++r) {
        row[r][v] = !labels.empty() && labels[v] != own[r] ? kUnreachable
                                                            : static_cast<float>(std::max(0.0, phi[r] - base[r]));
      }
    }
  };
  if (split) {
    parallel_for(n, threads, write);
  } else {
    write(0, n);
  }
  for (std::size_t r = 0; r < k; ++r) row[r][sources[r]] = 0.0f;
}

void HeatGeodesics::distances(const EdgeGraph& graph, std::uint32_t source, std::span<float> out,
                              unsigned threads) const {
  const std::span<float> rows[1] = {out};
  distances(graph, std::span<const std::uint32_t>(&source, 1), rows, threads);
}

namespace {

// A solve's work vectors, kept per thread between calls (fresh pages cost more than the solve's
// arithmetic). One set per call in progress on the thread, not one per thread: a thread that
// waits inside a solve's parallel_for runs queued chunks meanwhile, of any call (parallel.h),
// and when two matches run at once (two jobs of the daemon, a part's two runs) such a chunk may
// be another solve, which must not write into the waiting solve's vectors.
struct SolveScratch {
  std::vector<double, BulkAllocator<double>> x, div;
};

class ScratchLease {
 public:
  ScratchLease() {
    if (spare().empty()) {
      held_ = std::make_unique<SolveScratch>();
    } else {
      held_ = std::move(spare().back());
      spare().pop_back();
    }
  }
  ~ScratchLease() { spare().push_back(std::move(held_)); }
  ScratchLease(const ScratchLease&) = delete;
  ScratchLease& operator=(const ScratchLease&) = delete;
  SolveScratch& operator*() { return *held_; }

 private:
  static std::vector<std::unique_ptr<SolveScratch>>& spare() {
    thread_local std::vector<std::unique_ptr<SolveScratch>> sets;
    return sets;
  }
  std::unique_ptr<SolveScratch> held_;
};

}  // namespace

void HeatGeodesics::distances(const EdgeGraph& graph, std::span<const std::uint32_t> sources,
                              std::span<const std::span<float>> out, unsigned threads) const {
  ScratchLease lease;
  auto& x = (*lease).x;
  auto& div = (*lease).div;
  for (std::size_t b = 0; b < sources.size(); b += kBlock) {
    const std::size_t k = std::min(kBlock, sources.size() - b);
    const auto s = sources.subspan(b, k);
    const auto o = out.subspan(b, k);
    if (k == 1) {
      impl_->block<1>(graph, s, o, x, div, threads);
    } else if (k == 2) {
      impl_->block<2>(graph, s, o, x, div, threads);
    } else if (k <= 4) {
      impl_->block<4>(graph, s, o, x, div, threads);
    } else {
      impl_->block<8>(graph, s, o, x, div, threads);
    }
  }
}

std::size_t HeatGeodesics::bytes() const {
  const Impl& m = *impl_;
  return m.heat.bytes() + m.poisson.bytes() + m.order.size() * sizeof(std::uint32_t) +
         m.faces.size() * (sizeof(m.faces[0]) + sizeof(m.gradient[0]) + sizeof(m.divergence[0])) + m.side.size() +
         (m.part_faces[0].size() + m.part_faces[1].size() + m.top_faces.size()) * sizeof(std::uint32_t);
}

}  // namespace isocorr
