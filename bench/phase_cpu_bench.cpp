// CPU time (all threads) of each phase of a match, measured (never asserted): on a machine
// shared with other work, wall time moves with the load while the CPU a phase takes moves far
// less, and the phases' exponents in N come from these figures (docs/algorithm.md, *Growth
// with N*).
//
//   isocorr_bench_phases SOURCE TARGET [-n N] [--seed S] [--threads T]
//       reads both meshes, prepares them (prepare_pair) and runs the match (Matcher::run) with
//       default options otherwise, and prints one line: N, the process CPU seconds of the
//       preparation (geodesics), of each phase the matcher reports (phi, GA with its polish,
//       adaptive sampling with the re-assignment) and of the whole run after the preparation,
//       and the final D_iso. Compare two builds by running both alternately, process by
//       process.
#include <CLI/CLI.hpp>

#include <time.h>

#include <cstdio>
#include <map>

#include "isocorr/matching/correspondence.h"
#include "isocorr/matching/matcher.h"
#include "isocorr/mesh/mesh_io.h"

namespace {

double process_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// Sums the CPU time between each phase's start and finish events.
class PhaseClock final : public isocorr::ProgressSink {
 public:
  void phase_started(isocorr::Phase phase) override { start_[phase] = process_cpu_seconds(); }
  void phase_finished(isocorr::Phase phase, double) override { total_[phase] += process_cpu_seconds() - start_[phase]; }
  double total(isocorr::Phase phase) const {
    const auto it = total_.find(phase);
    return it == total_.end() ? 0.0 : it->second;
  }

 private:
  std::map<isocorr::Phase, double> start_, total_;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"CPU time per phase of a match"};
  std::string source_path, target_path;
  isocorr::MatchOptions options;
  app.add_option("source", source_path, "Source mesh")->required();
  app.add_option("target", target_path, "Target mesh")->required();
  app.add_option("--samples,-n", options.samples, "N")->capture_default_str()->check(CLI::Range(3, 5000));
  app.add_option("--seed", options.seed, "Seed")->capture_default_str();
  app.add_option("--threads", options.threads, "Threads (0: one per core)")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  auto source = isocorr::read_mesh(source_path);
  auto target = isocorr::read_mesh(target_path);
  if (!source || !target) {
    std::fprintf(stderr, "isocorr_bench_phases: %s\n", (source ? target.error() : source.error()).message.c_str());
    return 3;
  }
  PhaseClock clock;
  const double t0 = process_cpu_seconds();
  auto prepared = isocorr::prepare_pair(std::move(*source), std::move(*target), options, &clock);
  const double t1 = process_cpu_seconds();
  if (!prepared) {
    std::fprintf(stderr, "isocorr_bench_phases: %s\n", prepared.error().message.c_str());
    return 3;
  }
  auto matcher = isocorr::Matcher::create(prepared->first, prepared->second, options);
  if (!matcher) {
    std::fprintf(stderr, "isocorr_bench_phases: %s\n", matcher.error().message.c_str());
    return 3;
  }
  auto result = matcher->run(&clock);
  const double t2 = process_cpu_seconds();
  if (!result) {
    std::fprintf(stderr, "isocorr_bench_phases: %s\n", result.error().message.c_str());
    return 3;
  }
  using isocorr::Phase;
  std::printf("N %zu  preparation %.2f s  phi %.2f s  GA %.2f s  adaptive %.2f s  run %.2f s  D_iso %.6f\n",
              options.samples, t1 - t0, clock.total(Phase::kInitialBijection), clock.total(Phase::kGeneticAlgorithm),
              clock.total(Phase::kAdaptiveSampling), t2 - t1, result->d_iso);
  return 0;
}
