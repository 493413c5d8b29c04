#include "isocorr/matching/confidence_model.h"

#include <algorithm>
#include <cmath>

#include "isocorr/matching/confidence.h"

namespace isocorr {
namespace {

// Fitted by bench/fit_confidence.py (docs/algorithm.md, Confidence, has the commands, the runs
// and the calibration); raw feature units, in the order of kConfidenceFeatureNames. A weight of
// 0: the feature did not improve the cross-validated fit and was left out of it.
struct Coefficients {
  double intercept;
  std::array<double, 11> weights;
};
// Full matches: 286 labelled runs (`--model full`, the default), refit with the surface fit.
constexpr Coefficients kFullMatchModel = {
    -1.4423, {0.0, 4.6281, 0.0, 0.0, -4.1907, 0.0, 0.0, 0.0, -7.5266, -1.7602, -1.7744}};
// Landmarks from phi alone: the 23 complete training pairs' landmark sets (`--model phi-landmarks`).
constexpr Coefficients kPhiLandmarksModel = {-3.8853, {-1.6284, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0}};

}  // namespace

ConfidenceFeatures confidence_features(const MatchResult& r) {
  ConfidenceFeatures f;
  f.log_d_iso = std::log(std::max(r.d_iso, 1e-4));
  f.orientation = std::isnan(r.orientation_score) ? 0.5 : r.orientation_score;
  if (r.restarts.size() > 1 && r.kept_restart < r.restarts.size()) {
    const double kept = r.restarts[r.kept_restart].objective;
    for (std::size_t k = 0; k < r.restarts.size(); ++k) {
      const RestartRun& run = r.restarts[k];
      if (k != r.kept_restart && std::abs(run.objective - kept) <= kNearObjective * std::abs(kept)) {
        f.restart_disagreement = std::max(f.restart_disagreement, 1 - run.agreement);
      }
    }
  }
  f.log_gap = std::log(std::min(r.runner_up_gap, 1.0) + 1e-3);  // an infinite gap (no rival) counts as 1
  f.part = r.partial.part == "none" ? 0.0 : 1.0;
  f.area = f.part > 0 ? std::min(r.partial.area_ratio, 1.0) : 1.0;
  f.runs_disagreement = std::isnan(r.partial.runs_agreement) ? 0.0 : 1 - r.partial.runs_agreement;
  f.uncovered = f.part > 0 && !std::isnan(r.partial.uncovered_share) ? r.partial.uncovered_share : 0.0;
  f.rigidity = f.part == 0                   ? 0.0
               : std::isnan(r.local_rigidity) ? ConfidenceFeatures::kUnknownRigidity
                                              : r.local_rigidity;
  f.interior_gap = f.part > 0 && r.partial.gap_matches >= ConfidenceFeatures::kHoleWitnesses ? 1.0 : 0.0;
  f.surface_fit = f.part == 0 || std::isnan(r.surface_fit)
                      ? 0.0
                      : std::log(std::max(r.surface_fit, ConfidenceFeatures::kSurfaceFitFloor));
  return f;
}

double right_probability(const ConfidenceFeatures& features, ConfidenceModel model) {
  const Coefficients& c = model == ConfidenceModel::kFullMatch ? kFullMatchModel : kPhiLandmarksModel;
  const auto x = features.values();
  double z = c.intercept;
  for (std::size_t k = 0; k < x.size(); ++k) z += c.weights[k] * x[k];
  return 1 / (1 + std::exp(-z));
}

}  // namespace isocorr
