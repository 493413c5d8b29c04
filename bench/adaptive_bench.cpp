// Adaptive sampling alone, measured (never asserted): the stage's own cost at large N, apart
// from the GA and the geodesics before it.
//
//   isocorr_bench_adaptive SOURCE TARGET [-n N] [--sweeps S] [--runs R] [--threads T]
//       prepares both meshes with N samples (edge paths), starts from a map that sends source
//       sample k to a neighbour of the same vertex id on the target (for pairs with identity
//       ground truth, e.g. SCAPE: a map one ring off), runs S sweeps R times and prints each
//       run's thread CPU time (with --threads 1 the load of other processes hardly changes it;
//       otherwise wall time), its sweeps, moves and final D_iso. Compare two builds by running
//       both alternately, process by process: a process's memory layout moves its figure by a
//       few percent.
#include <CLI/CLI.hpp>

#include <time.h>

#include <chrono>
#include <cstdio>

#include "isocorr/mesh/mesh_io.h"
#include "isocorr/refinement/adaptive_sampling.h"
#include "isocorr/sampling/shape_preparation.h"

namespace {

double thread_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"adaptive sampling alone"};
  std::string source_path, target_path;
  std::size_t samples = 1000;
  unsigned sweeps = 3, runs = 3, threads = 1;
  app.add_option("source", source_path, "Source mesh")->required();
  app.add_option("target", target_path, "Target mesh (vertex ids corresponding to the source's)")->required();
  app.add_option("--samples,-n", samples, "N")->capture_default_str()->check(CLI::Range(3, 100000));
  app.add_option("--sweeps", sweeps, "Sweeps a run")->capture_default_str()->check(CLI::Range(1u, 1000u));
  app.add_option("--runs", runs, "Runs")->capture_default_str()->check(CLI::Range(1u, 1000u));
  app.add_option("--threads", threads, "Threads of the stage (0: one per core)")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  auto source_mesh = isocorr::read_mesh(source_path);
  auto target_mesh = isocorr::read_mesh(target_path);
  if (!source_mesh || !target_mesh) {
    std::fprintf(stderr, "isocorr_bench_adaptive: %s\n",
                 (source_mesh ? target_mesh.error() : source_mesh.error()).message.c_str());
    return 3;
  }
  if (source_mesh->n_vertices() != target_mesh->n_vertices()) {
    std::fprintf(stderr, "isocorr_bench_adaptive: the meshes' vertex counts differ (the start map needs shared ids)\n");
    return 2;
  }
  auto source = isocorr::prepare_shape(std::move(*source_mesh), samples);
  auto target = isocorr::prepare_shape(std::move(*target_mesh), samples);
  if (!source || !target) {
    std::fprintf(stderr, "isocorr_bench_adaptive: %s\n", (source ? target.error() : source.error()).message.c_str());
    return 3;
  }
  isocorr::GeodesicRows start(target->graph.n_vertices());
  start.reserve(samples);
  isocorr::DijkstraWorkspace work;
  for (std::size_t i = 0; i < samples; ++i) {
    const auto ring = target->graph.neighbors(source->samples.vertex(i));
    start.compute(target->graph, ring.empty() ? source->samples.vertex(i) : ring[0].vertex, work);
  }
  std::printf("N %zu, %u sweeps a run, %u thread(s)\n", samples, sweeps, threads);
  for (unsigned r = 0; r < runs; ++r) {
    isocorr::GeodesicRows rows = start;
    const double cpu0 = thread_cpu_seconds();
    const auto wall0 = std::chrono::steady_clock::now();
    auto result = isocorr::adaptive_sampling({.source = source->samples,
                                              .target_graph = target->graph,
                                              .target_diameter = target->diameter,
                                              .target_rows = std::move(rows)},
                                             isocorr::AdaptiveSamplingOptions{}, {.threads = threads},
                                             {.max_sweeps = sweeps});
    const double cpu = thread_cpu_seconds() - cpu0;
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    if (!result) {
      std::fprintf(stderr, "isocorr_bench_adaptive: %s\n", result.error().message.c_str());
      return 1;
    }
    std::printf("run %u: %s %.3f s, sweeps %u, moves %u, D_iso %.9f\n", r + 1, threads == 1 ? "thread CPU" : "wall",
                threads == 1 ? cpu : wall, result->sweeps, result->moves, result->d_iso_after);
  }
  return 0;
}
