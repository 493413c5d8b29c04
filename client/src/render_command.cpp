#include <algorithm>
#include <cstdio>
#include <memory>

#include "commands.h"
#include "exit_codes.h"
#include "isocorr/mesh/edge_graph.h"
#include "isocorr/evaluation/evaluation.h"
#include "isocorr/geodesics/geodesics.h"
#include "isocorr/mesh/mesh_io.h"
#include "isocorr/util/parallel.h"
#include "isocorr/render/render.h"
#include "mesh_loading.h"

namespace isocorr::cli {
namespace {

struct RenderArgs {
  std::string source, target, pairs, png_path, ply_prefix;
  std::size_t width = 1600, height = 800, max_marks = 400;
  double radius = 0.02;
  unsigned threads = 0;
};

// Geodesic rows of the given vertices, over all cores.
GeodesicRows rows_of(const TriangleMesh& mesh, const std::vector<std::uint32_t>& vertices, unsigned threads) {
  const EdgeGraph graph = EdgeGraph::build(mesh);
  GeodesicRows rows(mesh.n_vertices());
  for (std::uint32_t v : vertices) rows.append(v);
  parallel_for(vertices.size(), threads, [&](std::size_t b, std::size_t e) {
    DijkstraWorkspace work;
    for (std::size_t i = b; i < e; ++i) dijkstra(graph, vertices[i], rows.mutable_row(i), work);
  });
  return rows;
}

double largest_finite(const GeodesicRows& rows) {
  double m = 0;
  for (std::size_t i = 0; i < rows.n_rows(); ++i) {
    for (float d : rows.row(i)) {
      if (d != kUnreachable) m = std::max(m, static_cast<double>(d));
    }
  }
  return m;
}

// Dense maps: every source vertex coloured by its position (a smooth rainbow over the shape),
// every mapped target vertex by the colour of its source vertex.
void colour_dense(const TriangleMesh& s, const TriangleMesh& t, const VertexPairs& pairs, std::vector<Rgb>& cs,
                  std::vector<Rgb>& ct) {
  Vec3 lo = s.positions.front(), hi = lo;
  for (const Vec3& p : s.positions) {
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], p[k]);
      hi[k] = std::max(hi[k], p[k]);
    }
  }
  cs.assign(s.n_vertices(), {});
  for (std::size_t v = 0; v < s.n_vertices(); ++v) {
    std::uint8_t c[3];
    for (int k = 0; k < 3; ++k) {
      const double u = hi[k] > lo[k] ? (s.positions[v][k] - lo[k]) / (hi[k] - lo[k]) : 0.5;
      c[k] = static_cast<std::uint8_t>(40 + 215 * u);
    }
    cs[v] = {c[0], c[1], c[2]};
  }
  ct.assign(t.n_vertices(), {150, 150, 150});
  for (std::size_t i = 0; i < pairs.source.size(); ++i) ct[pairs.target[i]] = cs[pairs.source[i]];
}

int run_render(const RenderArgs& a) {
  if (a.png_path.empty() && a.ply_prefix.empty()) {
    return report_error(invalid_argument("nothing to write: give --png FILE and/or --ply PREFIX"));
  }
  auto meshes = load_pair(a.source, a.target);
  if (!meshes) return report_error(meshes.error());
  auto pairs = read_pairs(a.pairs);
  if (!pairs) return report_error(pairs.error());
  for (std::size_t i = 0; i < pairs->source.size(); ++i) {
    if (pairs->source[i] >= meshes->source.n_vertices() || pairs->target[i] >= meshes->target.n_vertices()) {
      return report_error(invalid_argument(a.pairs + ": pair " + std::to_string(i + 1) + " (" +
                                           std::to_string(pairs->source[i]) + " " + std::to_string(pairs->target[i]) +
                                           ") refers to a vertex the meshes do not have"));
    }
  }
  if (pairs->source.empty()) return report_error(invalid_argument(a.pairs + ": no pairs"));
  std::vector<Rgb> cs, ct;
  const bool dense = pairs->source.size() > a.max_marks;
  if (dense) {
    colour_dense(meshes->source, meshes->target, *pairs, cs, ct);
  } else {
    const GeodesicRows rs = rows_of(meshes->source, pairs->source, a.threads);
    const GeodesicRows rt = rows_of(meshes->target, pairs->target, a.threads);
    cs = colour_by_matches(rs, a.radius * largest_finite(rs));
    ct = colour_by_matches(rt, a.radius * largest_finite(rt));
  }
  std::vector<std::pair<std::uint32_t, std::uint32_t>> matches;
  for (std::size_t i = 0; i < pairs->source.size(); ++i) matches.emplace_back(pairs->source[i], pairs->target[i]);
  if (!a.png_path.empty()) {
    const Image image = render_pair(meshes->source, cs, meshes->target, ct, matches,
                                    {.width = a.width, .height = a.height});
    if (Status s = write_png(image, a.png_path); !s) return report_error(s.error());
    std::printf("isocorr render: %s (%zux%zu, %zu %s)\n", a.png_path.c_str(), a.width, a.height,
                pairs->source.size(), dense ? "pairs, dense colouring" : "matches marked");
  }
  if (!a.ply_prefix.empty()) {
    const std::string ps = a.ply_prefix + "_source.ply", pt = a.ply_prefix + "_target.ply";
    if (Status s = write_coloured_ply(meshes->source, cs, ps); !s) return report_error(s.error());
    if (Status s = write_coloured_ply(meshes->target, ct, pt); !s) return report_error(s.error());
    std::printf("isocorr render: %s, %s (vertex colours)\n", ps.c_str(), pt.c_str());
  }
  return kExitOk;
}

}  // namespace

Runner add_render_command(CLI::App& app) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* cmd = app.add_subcommand("render", "Picture a correspondence: both meshes side by side, matches "
                                               "coloured alike (PNG and/or coloured PLY)");
  cmd->add_option("source", args->source, "Source mesh")->required();
  cmd->add_option("target", args->target, "Target mesh")->required();
  cmd->add_option("pairs", args->pairs, "Pairs file ('source_vertex target_vertex' lines)")->required();
  cmd->add_option("--png", args->png_path, "Write the side-by-side picture here");
  cmd->add_option("--ply", args->ply_prefix, "Write PREFIX_source.ply and PREFIX_target.ply with vertex colours");
  cmd->add_option("--width", args->width, "Picture width in pixels")->check(CLI::Range(64, 8192))->capture_default_str();
  cmd->add_option("--height", args->height, "Picture height in pixels")->check(CLI::Range(64, 8192))->capture_default_str();
  cmd->add_option("--radius", args->radius, "Radius of each match's colour patch (fraction of the diameter)")
      ->check(CLI::Range(0.001, 0.5))->capture_default_str();
  cmd->add_option("--max-marks", args->max_marks,
                  "More pairs than this are drawn as a dense map (colour by source position)")
      ->capture_default_str();
  cmd->add_option("--threads", args->threads, "Threads for the geodesics (0: one per core)");
  return [args] { return run_render(*args); };
}

}  // namespace isocorr::cli
