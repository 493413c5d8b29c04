#include "terminal_progress.h"

#include <unistd.h>

#include <cstdio>
#include <iostream>

namespace isocorr::cli {

bool stderr_is_terminal() { return ::isatty(STDERR_FILENO) == 1; }

void TerminalProgress::redraw(const std::string& line, bool force) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (!force && now - last_ < std::chrono::milliseconds(100)) return;
  last_ = now;
  std::cerr << "\r\033[K" << line << std::flush;
  line_open_ = true;
}

void TerminalProgress::phase_started(Phase phase) {
  redraw(std::string(phase_name(phase)) + " ...", true);
}

void TerminalProgress::phase_finished(Phase phase, double seconds) {
  if (!enabled_) return;
  char buf[128];
  std::snprintf(buf, sizeof buf, "%-18s done in %.2f s", phase_name(phase), seconds);
  std::cerr << "\r\033[K" << buf << '\n' << std::flush;
  line_open_ = false;
}

void TerminalProgress::generation(Phase phase, const GenerationStats& s) {
  char buf[192];
  std::snprintf(buf, sizeof buf, "%s  generation %u  best fitness %.5f  D_iso %.4f  mean %.5f  %.2f s",
                phase_name(phase), s.generation, s.best_fitness, s.best_d_iso, s.mean_fitness,
                s.elapsed_seconds);
  redraw(buf, false);
}

void TerminalProgress::adaptive_iteration(const AdaptiveSamplingStats& s) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "adaptive_sampling  sweep %u  moved %u  energy %.5f  D_iso %.4f  %.2f s",
                s.iteration, s.moved, s.energy, s.d_iso, s.elapsed_seconds);
  redraw(buf, false);
}

void TerminalProgress::bijection_chosen(const BijectionChoiceStats& s) {
  if (!enabled_) return;
  char buf[224];
  int n = std::snprintf(buf, sizeof buf, "%-18s %zu extremity matches; alternative %zu of %zu chosen among %zu finalists",
                        "initial_bijection", s.extremity_matches, s.chosen, s.alternatives, s.finalists);
  if (s.orientation >= 0 && n > 0 && static_cast<std::size_t>(n) < sizeof buf) {
    n += std::snprintf(buf + n, sizeof buf - static_cast<std::size_t>(n), "; orientation %.0f%%", 100 * s.orientation);
  }
  if (s.runner_up_gap >= 0 && n > 0 && static_cast<std::size_t>(n) < sizeof buf) {
    std::snprintf(buf + n, sizeof buf - static_cast<std::size_t>(n), "; runner-up %.0f%% behind%s", 100 * s.runner_up_gap,
                  s.ambiguous ? " (ambiguous)" : "");
  }
  std::cerr << "\r\033[K" << buf << '\n' << std::flush;
  line_open_ = false;
}

}  // namespace isocorr::cli
