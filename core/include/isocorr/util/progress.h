// How core tells its caller what it is doing (a sink of progress events) and how the caller
// stops it (a cancellation token polled between steps). Core never logs and never blocks.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

namespace isocorr {

enum class Phase { kLoading, kGeodesics, kInitialBijection, kGeneticAlgorithm, kAdaptiveSampling };

// Stable lower-case phase name ("loading", "geodesics", "initial_bijection",
// "genetic_algorithm", "adaptive_sampling").
const char* phase_name(Phase phase);

struct GenerationStats {
  std::uint32_t generation = 0;  // 1-based
  double best_fitness = 0;       // 1 - D_iso of the elite, with phi' = phi (paper Sec. 4.5)
  double mean_fitness = 0;
  double best_d_iso = 0;         // D_iso of the elite over the full map (Eq. 1-2)
  std::uint64_t swaps = 0;       // mutation swaps made in this generation
  double elapsed_seconds = 0;    // since the phase started
};

struct AdaptiveSamplingStats {
  std::uint32_t iteration = 0;   // 1-based sweep number
  std::uint32_t moved = 0;       // target samples moved in this sweep
  double energy = 0;             // Eq. 5 (normalised, see docs/algorithm.md)
  double d_iso = 0;              // D_iso of the current map
  double elapsed_seconds = 0;
};

// Which alternative of the initial bijection was chosen, and how sure the choice is.
struct BijectionChoiceStats {
  std::size_t extremity_matches = 0;   // matches in phi
  std::size_t alternatives = 0;        // alternatives of phi scored
  std::size_t finalists = 0;           // distinct maps that reached the final choice
  std::size_t chosen = 0;              // index of the chosen alternative (0: the small GA's best)
  double orientation = -1;             // orientation score of its map in [0, 1]; -1: unknown
  double runner_up_gap = -1;           // relative score gap to the runner-up; -1: no runner-up
  bool ambiguous = false;              // the gap is below the ambiguity threshold
};

// Receives events on the thread that runs the job. Implementations must be quick (copy and
// return); the default implementations ignore the event.
class ProgressSink {
 public:
  virtual ~ProgressSink() = default;
  virtual void phase_started(Phase) {}
  virtual void phase_finished(Phase, double /*seconds*/) {}
  virtual void generation(Phase, const GenerationStats&) {}
  virtual void adaptive_iteration(const AdaptiveSamplingStats&) {}
  virtual void bijection_chosen(const BijectionChoiceStats&) {}
};

// Set from any thread; polled by core between generations, sweeps and Dijkstra runs.
// An optional deadline makes the token report kDeadlineExceeded once passed.
class CancelToken {
 public:
  using Clock = std::chrono::steady_clock;
  void cancel() { cancelled_.store(true, std::memory_order_relaxed); }
  void set_deadline(Clock::time_point deadline) { deadline_ = deadline; }
  bool cancelled() const { return cancelled_.load(std::memory_order_relaxed); }
  bool deadline_passed() const { return deadline_ && Clock::now() >= *deadline_; }
  bool stop_requested() const { return cancelled() || deadline_passed(); }

 private:
  std::atomic<bool> cancelled_{false};
  std::optional<Clock::time_point> deadline_;
};

}  // namespace isocorr
