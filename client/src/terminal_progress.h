// A progress sink that keeps one status line up to date on stderr (a terminal), at most ten
// redraws a second, and prints one line per finished phase.
#pragma once

#include <chrono>
#include <string>

#include "isocorr/util/progress.h"

namespace isocorr::cli {

class TerminalProgress final : public ProgressSink {
 public:
  explicit TerminalProgress(bool enabled) : enabled_(enabled) {}
  void phase_started(Phase phase) override;
  void phase_finished(Phase phase, double seconds) override;
  void generation(Phase phase, const GenerationStats& stats) override;
  void adaptive_iteration(const AdaptiveSamplingStats& stats) override;
  void bijection_chosen(const BijectionChoiceStats& stats) override;

 private:
  void redraw(const std::string& line, bool force);
  bool enabled_;
  std::chrono::steady_clock::time_point last_{};
  bool line_open_ = false;
};

// Whether stderr is a terminal.
bool stderr_is_terminal();

}  // namespace isocorr::cli
