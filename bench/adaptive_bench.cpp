// The adaptive stage's two parts alone, measured (never asserted): their own cost at large N,
// apart from the GA and the geodesics before them.
//
//   isocorr_bench_adaptive SOURCE TARGET [-n N] [--sweeps S] [--runs R] [--threads T] [--reassign]
//       prepares both meshes with N samples (edge paths), starts from a map that sends source
//       sample k to a neighbour of the same vertex id on the target (for pairs with identity
//       ground truth, e.g. SCAPE: a map one ring off), runs adaptive sampling for S sweeps R
//       times — or with --reassign the re-assignment onto candidates (candidate_refinement.h,
//       default options) onto every k-th vertex id, about 3 N of them — and prints each run's
//       thread CPU time (with --threads 1 the load of other processes hardly changes it;
//       otherwise wall time), its sweeps or rounds, moves and final D_iso. Compare two builds by
//       running both alternately, process by process: a process's memory layout moves its
//       figure by a few percent.
#include <CLI/CLI.hpp>

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "isocorr/mesh/mesh_io.h"
#include "isocorr/refinement/adaptive_sampling.h"
#include "isocorr/refinement/candidate_refinement.h"
#include "isocorr/refinement/locality_weights.h"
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
  bool reassign = false;
  app.add_flag("--reassign", reassign, "The re-assignment onto candidates instead of adaptive sampling");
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
  std::vector<std::uint32_t> candidates;
  const std::size_t every = std::max<std::size_t>(1, target->graph.n_vertices() / (3 * samples));
  for (std::size_t v = 0; v < target->graph.n_vertices(); v += every) candidates.push_back(static_cast<std::uint32_t>(v));
  if (reassign) {
    std::printf("N %zu, re-assignment onto %zu candidates, %u thread(s)\n", samples, candidates.size(), threads);
  } else {
    std::printf("N %zu, %u sweeps a run, %u thread(s)\n", samples, sweeps, threads);
  }
  for (unsigned r = 0; r < runs; ++r) {
    isocorr::GeodesicRows rows = start;
    const double cpu0 = thread_cpu_seconds();
    const auto wall0 = std::chrono::steady_clock::now();
    std::uint32_t steps = 0, moves = 0;
    double d_iso = 0;
    if (reassign) {
      auto stats = isocorr::refine_on_candidates({.source = source->samples,
                                                  .target_graph = target->graph,
                                                  .target_diameter = target->diameter,
                                                  .candidates = candidates},
                                                 rows, isocorr::CandidateRefinementOptions{}, {.threads = threads});
      if (!stats) {
        std::fprintf(stderr, "isocorr_bench_adaptive: %s\n", stats.error().message.c_str());
        return 1;
      }
      steps = stats->rounds;
      moves = stats->moves;
      d_iso = isocorr::weighted_map_d_iso(source->samples, rows, target->diameter, {});
    } else {
      auto result = isocorr::adaptive_sampling({.source = source->samples,
                                                .target_graph = target->graph,
                                                .target_diameter = target->diameter,
                                                .target_rows = std::move(rows)},
                                               isocorr::AdaptiveSamplingOptions{}, {.threads = threads},
                                               {.max_sweeps = sweeps});
      if (!result) {
        std::fprintf(stderr, "isocorr_bench_adaptive: %s\n", result.error().message.c_str());
        return 1;
      }
      steps = result->sweeps;
      moves = result->moves;
      d_iso = result->d_iso_after;
    }
    const double cpu = thread_cpu_seconds() - cpu0;
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    std::printf("run %u: %s %.3f s, %s %u, moves %u, D_iso %.9f\n", r + 1, threads == 1 ? "thread CPU" : "wall",
                threads == 1 ? cpu : wall, reassign ? "rounds" : "sweeps", steps, moves, d_iso);
  }
  return 0;
}
