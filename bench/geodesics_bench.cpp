// Single-source Dijkstra throughput on one mesh: the pipeline's dominant cost (one run per
// sample for sampling, one per adaptive-sampling move).
//
//   isocorr_bench_geodesics MESH [--runs K] [--method dijkstra|heat] [--block B] [--threads T]
//       prints the edge graph's build time, the set-up time (heat: factorisation), ms per run
//       and vertices per second;
//       heat with --block B solves B sources per call (HeatGeodesics' blocked solve)
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <memory>
#include <span>
#include <vector>

#include "isocorr/mesh/edge_graph.h"
#include "isocorr/geodesics/geodesics.h"
#include "isocorr/geodesics/heat_geodesics.h"
#include "isocorr/mesh/mesh_io.h"

int main(int argc, char** argv) {
  CLI::App app{"Dijkstra throughput on one mesh"};
  std::string path;
  unsigned runs = 50;
  app.add_option("mesh", path, "Mesh file")->required();
  app.add_option("--runs", runs, "Number of single-source runs")->check(CLI::Range(1u, 100000u));
  std::string method = "dijkstra";
  app.add_option("--method", method, "dijkstra or heat")->check(CLI::IsMember({"dijkstra", "heat"}));
  unsigned block = 1;
  app.add_option("--block", block, "Heat: sources per call")->check(CLI::Range(1u, 64u));
  unsigned threads = 1;
  app.add_option("--threads", threads, "Heat: threads of each solve (0: one per core)");
  CLI11_PARSE(app, argc, argv);
  auto mesh = isocorr::read_mesh(path);
  if (!mesh) {
    std::fprintf(stderr, "isocorr_bench_geodesics: %s\n", mesh.error().message.c_str());
    return 3;
  }
  const auto graph0 = std::chrono::steady_clock::now();
  const auto graph = isocorr::EdgeGraph::build(*mesh);
  const double graph_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - graph0).count();
  std::vector<float> rows(std::size_t{block} * graph.n_vertices());
  std::vector<std::span<float>> outs;
  for (unsigned b = 0; b < block; ++b) outs.emplace_back(rows.data() + std::size_t{b} * graph.n_vertices(), graph.n_vertices());
  const std::span<float> row = outs[0];
  std::vector<std::uint32_t> sources(block);
  isocorr::DijkstraWorkspace work;
  const auto setup0 = std::chrono::steady_clock::now();
  std::shared_ptr<const isocorr::HeatGeodesics> heat;
  if (method == "heat") {
    auto built = isocorr::HeatGeodesics::build(*mesh);
    if (!built) {
      std::fprintf(stderr, "isocorr_bench_geodesics: %s\n", built.error().message.c_str());
      return 3;
    }
    heat = *built;
  }
  const double setup = std::chrono::duration<double>(std::chrono::steady_clock::now() - setup0).count();
  double checksum = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (unsigned r = 0; r < runs; r += heat ? block : 1) {
    const auto source = static_cast<std::uint32_t>((static_cast<std::uint64_t>(r) * 7919u) % graph.n_vertices());
    if (heat) {
      for (unsigned b = 0; b < block; ++b) {
        sources[b] = static_cast<std::uint32_t>((static_cast<std::uint64_t>(r + b) * 7919u) % graph.n_vertices());
      }
      heat->distances(graph, sources, outs, threads);
    } else {
      isocorr::dijkstra(graph, source, row, work);
    }
    checksum += row[(source + 1) % row.size()];
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%s (%s): %zu vertices, %zu edges, edge graph %.1f ms, set-up %.3f s, %u runs: %.3f ms per run, %.1f M vertices/s "
              "(checksum %.6g)\n",
              path.c_str(), method.c_str(), graph.n_vertices(), graph.n_edges(), 1e3 * graph_seconds, setup, runs, 1e3 * seconds / runs,
              static_cast<double>(graph.n_vertices()) * runs / seconds / 1e6, checksum);
  return 0;
}
