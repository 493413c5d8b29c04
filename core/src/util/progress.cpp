#include "isocorr/util/progress.h"

namespace isocorr {

const char* phase_name(Phase phase) {
  switch (phase) {
    case Phase::kLoading: return "loading";
    case Phase::kGeodesics: return "geodesics";
    case Phase::kInitialBijection: return "initial_bijection";
    case Phase::kGeneticAlgorithm: return "genetic_algorithm";
    case Phase::kAdaptiveSampling: return "adaptive_sampling";
  }
  return "unknown";
}

}  // namespace isocorr
