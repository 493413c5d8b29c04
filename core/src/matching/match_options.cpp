#include "isocorr/matching/match_options.h"

#include <cmath>
#include <string>

namespace isocorr {

Status validate_options(const MatchOptions& o) {
  if (o.samples < 3) return invalid_argument("samples must be at least 3, got " + std::to_string(o.samples));
  if (o.samples > 5000) return invalid_argument("samples must be at most 5000, got " + std::to_string(o.samples));
  if (o.restarts < 1 || o.restarts > 16) {
    return invalid_argument("restarts must be between 1 and 16, got " + std::to_string(o.restarts));
  }
  if (o.restart_sweeps > 100) {
    return invalid_argument("restart sweeps must be between 0 and 100, got " + std::to_string(o.restart_sweeps));
  }
  if (!(o.tau > 0) || !std::isfinite(o.tau)) return invalid_argument("tau must be a positive number");
  if (o.ga.population != 0 && o.ga.population < 4) return invalid_argument("population must be at least 4");
  if (!(o.ga.crossover_rate >= 0 && o.ga.crossover_rate <= 1)) return invalid_argument("crossover rate must be in [0, 1]");
  if (!(o.ga.mutation_rate >= 0 && o.ga.mutation_rate <= 1)) return invalid_argument("mutation rate must be in [0, 1]");
  if (!(o.adaptive_sampling.alpha >= 0) || !std::isfinite(o.adaptive_sampling.alpha)) {
    return invalid_argument("adaptive sampling alpha must be a non-negative number");
  }
  if (!(o.adaptive_sampling.search_radius >= 0) || o.adaptive_sampling.search_radius > 1) {
    return invalid_argument("adaptive sampling search radius must be in [0, 1]");
  }
  if (!(o.adaptive_sampling.min_gain >= 0) || !std::isfinite(o.adaptive_sampling.min_gain)) {
    return invalid_argument("adaptive sampling minimum gain must be a non-negative number");
  }
  if (!(o.locality >= 0) || !std::isfinite(o.locality)) {
    return invalid_argument("locality must be a non-negative number (0: all sample pairs weigh alike)");
  }
  for (const double sigma : o.adaptive_stages) {
    if (!(sigma >= 0) || !std::isfinite(sigma)) {
      return invalid_argument("adaptive sampling stages must be non-negative numbers (0: all sample pairs alike)");
    }
  }
  if (o.adaptive_stages.size() > 8) return invalid_argument("adaptive sampling takes at most 8 stages before the last");
  if (o.candidate_factor > 16) return invalid_argument("candidate factor must be at most 16 (candidates per match)");
  if (o.candidate_rounds > 100) return invalid_argument("candidate rounds must be at most 100");
  if (o.adaptive_cycles < 1 || o.adaptive_cycles > 10) {
    return invalid_argument("adaptive cycles must be between 1 and 10, got " + std::to_string(o.adaptive_cycles));
  }
  if (!(o.outlier_factor >= 0) || !std::isfinite(o.outlier_factor)) {
    return invalid_argument("outlier factor must be a non-negative number (0: keep every match)");
  }
  if (!(o.selection.area_weight >= 0) || !std::isfinite(o.selection.area_weight)) {
    return invalid_argument("area weight must be a non-negative number");
  }
  if (o.selection.screening_sweeps > 100) return invalid_argument("screening sweeps must be at most 100");
  if (o.selection.ambiguous_screening_sweeps > 100) {
    return invalid_argument("ambiguous screening sweeps must be at most 100");
  }
  return Ok{};
}

std::uint32_t ga_generations(const MatchOptions& options) {
  if (options.ga.max_generations > 0) return options.ga.max_generations;
  return options.adaptive && !options.landmarks_only ? kGenerationsBeforeAdaptive : GaOptions{}.max_generations;
}

}  // namespace isocorr
