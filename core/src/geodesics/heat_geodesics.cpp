#include "isocorr/geodesics/heat_geodesics.h"

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "isocorr/geodesics/geodesics.h"

namespace isocorr {

using SparseMatrix = Eigen::SparseMatrix<double>;
using Solver = Eigen::SimplicialLDLT<SparseMatrix>;

struct HeatGeodesics::Impl {
  std::vector<Triangle> faces;
  std::vector<Eigen::Vector3d> positions;
  // Per face: unit normal, twice the area, and the cotangents of its angles at corners 0, 1, 2.
  std::vector<Eigen::Vector3d> normal;
  std::vector<double> double_area;
  std::vector<std::array<double, 3>> cot;
  std::vector<double> mass;
  Solver heat, poisson;
};

HeatGeodesics::HeatGeodesics() : impl_(std::make_unique<Impl>()) {}
HeatGeodesics::~HeatGeodesics() = default;

namespace {

// Cotangent of the angle between a and b, clamped so that needle triangles cannot blow up.
double cotangent(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double s = a.cross(b).norm();
  const double c = a.dot(b);
  if (s <= 1e-300) return 0.0;
  return std::clamp(c / s, -1e5, 1e5);
}

}  // namespace

Result<std::shared_ptr<const HeatGeodesics>> HeatGeodesics::build(const TriangleMesh& mesh, double time_factor) {
  std::shared_ptr<HeatGeodesics> out(new HeatGeodesics());
  Impl& m = *out->impl_;
  const std::size_t n = mesh.n_vertices();
  m.faces = mesh.triangles;
  m.positions.reserve(n);
  for (const Vec3& p : mesh.positions) m.positions.emplace_back(p[0], p[1], p[2]);
  m.normal.resize(m.faces.size());
  m.double_area.resize(m.faces.size());
  m.cot.resize(m.faces.size());
  m.mass.assign(n, 0.0);
  std::vector<Eigen::Triplet<double>> k_entries;
  k_entries.reserve(m.faces.size() * 12);
  double edge_sum = 0;
  std::size_t edge_count = 0;
  for (std::size_t f = 0; f < m.faces.size(); ++f) {
    const Triangle& t = m.faces[f];
    const Eigen::Vector3d& p0 = m.positions[t[0]];
    const Eigen::Vector3d& p1 = m.positions[t[1]];
    const Eigen::Vector3d& p2 = m.positions[t[2]];
    const Eigen::Vector3d nrm = (p1 - p0).cross(p2 - p0);
    const double a2 = nrm.norm();
    m.double_area[f] = a2;
    m.normal[f] = a2 > 0 ? Eigen::Vector3d(nrm / a2) : Eigen::Vector3d::Zero();
    m.cot[f] = {cotangent(p1 - p0, p2 - p0), cotangent(p2 - p1, p0 - p1), cotangent(p0 - p2, p1 - p2)};
    for (std::uint32_t v : t) m.mass[v] += a2 / 6.0;
    edge_sum += (p1 - p0).norm() + (p2 - p1).norm() + (p0 - p2).norm();
    edge_count += 3;
    // The edge opposite corner c joins corners c+1 and c+2; its weight is cot(angle at c) / 2.
    for (int c = 0; c < 3; ++c) {
      const std::uint32_t i = t[static_cast<std::size_t>((c + 1) % 3)], j = t[static_cast<std::size_t>((c + 2) % 3)];
      const double w = 0.5 * m.cot[f][static_cast<std::size_t>(c)];
      k_entries.emplace_back(i, j, -w);
      k_entries.emplace_back(j, i, -w);
      k_entries.emplace_back(i, i, w);
      k_entries.emplace_back(j, j, w);
    }
  }
  const double h = edge_count ? edge_sum / static_cast<double>(edge_count) : 0.0;
  if (!(h > 0)) return invalid_argument("heat geodesics: the mesh has no edges of positive length");
  // Isolated vertices (in no face) get a tiny mass so that both systems stay definite.
  double mean_mass = 0;
  for (double x : m.mass) mean_mass += x;
  mean_mass /= static_cast<double>(std::max<std::size_t>(1, n));
  for (double& x : m.mass) x = std::max(x, 1e-9 * mean_mass);
  SparseMatrix k(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
  k.setFromTriplets(k_entries.begin(), k_entries.end());
  SparseMatrix mass(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
  std::vector<Eigen::Triplet<double>> m_entries;
  m_entries.reserve(n);
  for (std::size_t v = 0; v < n; ++v) m_entries.emplace_back(v, v, m.mass[v]);
  mass.setFromTriplets(m_entries.begin(), m_entries.end());
  const double t = time_factor * h * h;
  m.heat.compute(mass + t * k);
  if (m.heat.info() != Eigen::Success) return invalid_argument("heat geodesics: the heat system cannot be factored");
  // K is singular (constants); a small multiple of M makes it definite without visible bias.
  m.poisson.compute(k + 1e-8 * mass / t);
  if (m.poisson.info() != Eigen::Success) return invalid_argument("heat geodesics: the Poisson system cannot be factored");
  return std::shared_ptr<const HeatGeodesics>(std::move(out));
}

void HeatGeodesics::distances(const EdgeGraph& graph, std::uint32_t source, std::span<float> out) const {
  const Impl& m = *impl_;
  const std::size_t n = m.positions.size();
  Eigen::VectorXd delta = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
  delta[source] = 1.0;
  const Eigen::VectorXd u = m.heat.solve(delta);
  // Divergence of X = -grad u / |grad u|, face by face.
  Eigen::VectorXd div = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
  for (std::size_t f = 0; f < m.faces.size(); ++f) {
    if (m.double_area[f] <= 0) continue;
    const Triangle& t = m.faces[f];
    Eigen::Vector3d grad = Eigen::Vector3d::Zero();
    for (int c = 0; c < 3; ++c) {
      // Edge opposite corner c, oriented with the face.
      const Eigen::Vector3d e = m.positions[t[static_cast<std::size_t>((c + 2) % 3)]] -
                                m.positions[t[static_cast<std::size_t>((c + 1) % 3)]];
      grad += u[t[static_cast<std::size_t>(c)]] * m.normal[f].cross(e);
    }
    const double len = grad.norm();
    if (len <= 0) continue;
    const Eigen::Vector3d x = -grad / len;
    for (int c = 0; c < 3; ++c) {
      const std::size_t c1 = static_cast<std::size_t>((c + 1) % 3), c2 = static_cast<std::size_t>((c + 2) % 3);
      const Eigen::Vector3d& pi = m.positions[t[static_cast<std::size_t>(c)]];
      const Eigen::Vector3d e1 = m.positions[t[c1]] - pi, e2 = m.positions[t[c2]] - pi;
      div[t[static_cast<std::size_t>(c)]] += 0.5 * (m.cot[f][c2] * e1.dot(x) + m.cot[f][c1] * e2.dot(x));
    }
  }
  // K phi = -div (K = -Laplacian), then shift so that the source is at 0.
  const Eigen::VectorXd phi = m.poisson.solve(-div);
  const double base = phi[source];
  const auto& labels = graph.component_labels();
  const std::uint32_t own = labels.empty() ? 0 : labels[source];
  for (std::size_t v = 0; v < n; ++v) {
    if (!labels.empty() && labels[v] != own) {
      out[v] = kUnreachable;
    } else {
      out[v] = static_cast<float>(std::max(0.0, phi[static_cast<Eigen::Index>(v)] - base));
    }
  }
  out[source] = 0.0f;
}

}  // namespace isocorr
