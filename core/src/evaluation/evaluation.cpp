#include "isocorr/evaluation/evaluation.h"

#include "isocorr/refinement/linear_assignment.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>
#include <sstream>
#include <unordered_set>

#include "isocorr/mesh/edge_graph.h"
#include "isocorr/sampling/farthest_point_sampling.h"
#include "isocorr/util/parallel.h"

namespace isocorr {
namespace {

// Strips a '#' comment and surrounding blanks; commas count as blanks.
std::string clean_line(std::string line) {
  if (const auto k = line.find('#'); k != std::string::npos) line.erase(k);
  std::replace(line.begin(), line.end(), ',', ' ');
  return line;
}

bool parse_int(const std::string& token, long long& out) {
  try {
    std::size_t used = 0;
    out = std::stoll(token, &used);
    return used == token.size();
  } catch (...) {
    return false;
  }
}

double normalised(float raw, double diameter) {
  return raw == kUnreachable ? 1.0 : raw / diameter;
}

}  // namespace

GroundTruth identity_ground_truth(std::size_t n) {
  GroundTruth gt;
  gt.target_of_source.resize(n);
  std::iota(gt.target_of_source.begin(), gt.target_of_source.end(), std::int64_t{0});
  gt.description = "identity on vertex ids";
  return gt;
}

Result<GroundTruth> read_ground_truth(const std::filesystem::path& path, std::size_t n_source,
                                      std::size_t n_target) {
  std::ifstream in(path);
  if (!in) return Error{ErrorCode::kNotFound, path.string() + ": cannot open ground truth"};
  GroundTruth gt;
  gt.description = "file " + path.string();
  std::string line;
  std::size_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    std::istringstream tokens(clean_line(line));
    std::string token;
    if (!(tokens >> token)) continue;
    long long id = 0;
    if (!parse_int(token, id)) {
      return invalid_argument(path.string() + ":" + std::to_string(number) + ": '" + token +
                              "' is not a vertex id");
    }
    if (id >= static_cast<long long>(n_target)) {
      return invalid_argument(path.string() + ":" + std::to_string(number) + ": target id " +
                              std::to_string(id) + " >= " + std::to_string(n_target) +
                              " target vertices");
    }
    gt.target_of_source.push_back(id < 0 ? -1 : id);
  }
  if (gt.target_of_source.size() != n_source) {
    return invalid_argument(path.string() + ": " + std::to_string(gt.target_of_source.size()) +
                            " ids, but the source has " + std::to_string(n_source) + " vertices");
  }
  return gt;
}

Result<VertexPairs> read_pairs(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) return Error{ErrorCode::kNotFound, path.string() + ": cannot open pairs file"};
  VertexPairs pairs;
  std::string line;
  std::size_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    std::istringstream tokens(clean_line(line));
    std::string a, b;
    if (!(tokens >> a)) continue;
    long long s = 0, t = 0;
    if (!(tokens >> b) || !parse_int(a, s) || !parse_int(b, t) || s < 0 || t < 0 ||
        s > 0xffffffffLL || t > 0xffffffffLL) {
      return invalid_argument(path.string() + ":" + std::to_string(number) +
                              ": expected 'source_vertex target_vertex' (two non-negative ids)");
    }
    pairs.source.push_back(static_cast<std::uint32_t>(s));
    pairs.target.push_back(static_cast<std::uint32_t>(t));
  }
  return pairs;
}

Status write_pairs(const std::filesystem::path& path, const VertexPairs& pairs,
                   const std::vector<std::string>& header) {
  std::ofstream out(path);
  if (!out) return Error{ErrorCode::kIo, path.string() + ": cannot open for writing"};
  for (const auto& line : header) out << "# " << line << '\n';
  for (std::size_t k = 0; k < pairs.source.size(); ++k) {
    out << pairs.source[k] << ' ' << pairs.target[k] << '\n';
  }
  out.close();
  if (!out) return Error{ErrorCode::kIo, path.string() + ": write failed"};
  return Ok{};
}

std::vector<double> error_curve_thresholds() {
  std::vector<double> t(101);
  for (std::size_t k = 0; k < t.size(); ++k) t[k] = 0.25 * static_cast<double>(k) / 100.0;
  return t;
}

MapEvaluation evaluate_map(const VertexPairs& pairs, const GeodesicRows& source_rows,
                           double source_diameter, const GeodesicRows& target_rows,
                           double target_diameter, const GroundTruth* gt) {
  MapEvaluation ev;
  const std::size_t n = pairs.source.size();
  ev.n_matches = n;
  ev.d_iso.assign(n, 0.0);
  if (n >= 2) {
    for (std::size_t i = 0; i < n; ++i) {
      const auto rs = source_rows.row(i);
      const auto rt = target_rows.row(i);
      double sum = 0;
      for (std::size_t l = 0; l < n; ++l) {
        sum += std::abs(normalised(rs[pairs.source[l]], source_diameter) -
                        normalised(rt[pairs.target[l]], target_diameter));
      }
      ev.d_iso[i] = sum / static_cast<double>(n - 1);
    }
    ev.D_iso = std::accumulate(ev.d_iso.begin(), ev.d_iso.end(), 0.0) / static_cast<double>(n);
  }
  std::unordered_set<std::uint32_t> s(pairs.source.begin(), pairs.source.end());
  std::unordered_set<std::uint32_t> t(pairs.target.begin(), pairs.target.end());
  ev.is_bijection = s.size() == n && t.size() == n;
  if (!gt) return ev;
  ev.has_ground_truth = true;
  ev.errors.assign(n, std::numeric_limits<double>::quiet_NaN());
  std::vector<double> known;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t src = pairs.source[i];
    if (src >= gt->target_of_source.size()) continue;
    const std::int64_t image = gt->target_of_source[src];
    if (image < 0) continue;
    ev.errors[i] = normalised(target_rows.row(i)[static_cast<std::size_t>(image)], target_diameter);
    known.push_back(ev.errors[i]);
  }
  ev.n_gt_known = known.size();
  const auto thresholds = error_curve_thresholds();
  ev.curve.assign(thresholds.size(), 0.0);
  if (!known.empty()) {
    ev.D_grd = std::accumulate(known.begin(), known.end(), 0.0) / static_cast<double>(known.size());
    ev.frac_err_above_0_1 = static_cast<double>(std::count_if(known.begin(), known.end(),
                                                              [](double e) { return e > kFlipErrorThreshold; })) /
                            static_cast<double>(known.size());
    std::sort(known.begin(), known.end());
    for (std::size_t k = 0; k < thresholds.size(); ++k) {
      const auto upto = std::upper_bound(known.begin(), known.end(), thresholds[k]) - known.begin();
      ev.curve[k] = static_cast<double>(upto) / static_cast<double>(known.size());
    }
  }
  return ev;
}

Result<MapEvaluation> evaluate_map_on_meshes(const TriangleMesh& source, const TriangleMesh& target,
                                             const VertexPairs& pairs, const GroundTruth* gt,
                                             unsigned threads, const EdgePathsAtHand& source_at_hand,
                                             const EdgePathsAtHand& target_at_hand) {
  if (pairs.source.size() != pairs.target.size()) return invalid_argument("pairs: lists differ in length");
  for (std::size_t k = 0; k < pairs.source.size(); ++k) {
    if (pairs.source[k] >= source.n_vertices()) {
      return invalid_argument("pair " + std::to_string(k) + ": source vertex " +
                              std::to_string(pairs.source[k]) + " >= " +
                              std::to_string(source.n_vertices()) + " source vertices");
    }
    if (pairs.target[k] >= target.n_vertices()) {
      return invalid_argument("pair " + std::to_string(k) + ": target vertex " +
                              std::to_string(pairs.target[k]) + " >= " +
                              std::to_string(target.n_vertices()) + " target vertices");
    }
  }
  const TriangleMesh* meshes[2] = {&source, &target};
  const std::vector<std::uint32_t>* ids[2] = {&pairs.source, &pairs.target};
  const EdgePathsAtHand* at_hand[2] = {&source_at_hand, &target_at_hand};
  for (int k = 0; k < 2; ++k) {
    const char* side = k == 0 ? "source" : "target";
    const EdgeGraph* graph = at_hand[k]->graph;
    if (graph && graph->n_vertices() != meshes[k]->n_vertices()) {
      return invalid_argument(std::string(side) + " graph at hand: " + std::to_string(graph->n_vertices()) +
                              " vertices, the mesh has " + std::to_string(meshes[k]->n_vertices()));
    }
    const GeodesicRows* rows = at_hand[k]->rows;
    if (!rows) continue;
    if (rows->n_vertices() != meshes[k]->n_vertices() || rows->n_rows() != ids[k]->size()) {
      return invalid_argument(std::string(side) + " rows at hand: " + std::to_string(rows->n_rows()) + " rows of " +
                              std::to_string(rows->n_vertices()) + " vertices, for " +
                              std::to_string(ids[k]->size()) + " pairs on " +
                              std::to_string(meshes[k]->n_vertices()) + " vertices");
    }
    for (std::size_t r = 0; r < rows->n_rows(); ++r) {
      if (rows->source(r) != (*ids[k])[r]) {
        return invalid_argument(std::string(side) + " rows at hand: row " + std::to_string(r) + " is vertex " +
                                std::to_string(rows->source(r)) + "'s, pair " + std::to_string(r) + " has vertex " +
                                std::to_string((*ids[k])[r]));
      }
    }
  }
  struct Side {
    EdgeGraph own_graph;
    GeodesicRows own_rows;
    double diameter = 0;
  };
  Side sides[2];
  std::string failure;
  parallel_for(2, threads, [&](std::size_t b, std::size_t e) {
    for (std::size_t k = b; k < e; ++k) {
      Side& side = sides[k];
      if (!at_hand[k]->graph) side.own_graph = EdgeGraph::build(*meshes[k]);
      const EdgeGraph& graph = at_hand[k]->graph ? *at_hand[k]->graph : side.own_graph;
      auto fps = farthest_point_sampling(graph, std::min(kReferenceSamples, graph.component_size(0)));
      if (!fps) {
        failure = fps.error().message;
        continue;
      }
      DijkstraWorkspace work;
      side.diameter = reference_diameter(graph, fps->start_row, fps->rows, work);
      if (at_hand[k]->rows) continue;
      side.own_rows = GeodesicRows(meshes[k]->n_vertices());
      side.own_rows.reserve(ids[k]->size());
      for (std::uint32_t v : *ids[k]) side.own_rows.compute(graph, v, work);
    }
  });
  if (!failure.empty()) return invalid_argument(failure);
  const GeodesicRows& source_rows = source_at_hand.rows ? *source_at_hand.rows : sides[0].own_rows;
  const GeodesicRows& target_rows = target_at_hand.rows ? *target_at_hand.rows : sides[1].own_rows;
  return evaluate_map(pairs, source_rows, sides[0].diameter, target_rows, sides[1].diameter, gt);
}

OracleMap best_bijection_onto_samples(std::span<const std::uint32_t> source_sample_vertices,
                                      const GeodesicRows& target_sample_rows, double target_diameter,
                                      const GroundTruth& gt) {
  const std::size_t n = source_sample_vertices.size();
  OracleMap out;
  if (n == 0 || target_sample_rows.n_rows() != n || !(target_diameter > 0)) return out;
  std::vector<double> cost(n * n, 0.0);
  std::vector<bool> known(n, false);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t v = source_sample_vertices[i];
    const std::int64_t g = v < gt.target_of_source.size() ? gt.target_of_source[v] : -1;
    if (g < 0 || static_cast<std::size_t>(g) >= target_sample_rows.n_vertices()) continue;
    known[i] = true;
    for (std::size_t j = 0; j < n; ++j) {
      const float d = target_sample_rows.row(j)[static_cast<std::size_t>(g)];
      cost[i * n + j] = d == kUnreachable ? 1.0 : std::min(1.0, d / target_diameter);
    }
  }
  const auto assignment = linear_assignment(cost, n);
  out.target_sample = assignment;
  double total = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!known[i]) continue;
    total += cost[i * n + assignment[i]];
    ++out.n_gt_known;
  }
  out.D_grd = out.n_gt_known ? total / static_cast<double>(out.n_gt_known) : 0.0;
  return out;
}

}  // namespace isocorr
