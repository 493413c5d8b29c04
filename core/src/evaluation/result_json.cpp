#include "isocorr/evaluation/result_json.h"

#include <cmath>
#include <fstream>
#include <string>

#include "isocorr/matching/confidence_model.h"

namespace isocorr {

using nlohmann::json;

json to_json(const MeshReport& r) {
  return {{"vertices", r.n_vertices},
          {"faces", r.n_faces},
          {"components", r.n_components},
          {"largest_component_vertices", r.largest_component_size},
          {"boundary_edges", r.boundary_edges},
          {"nonmanifold_edges", r.nonmanifold_edges},
          {"zero_area_faces", r.zero_area_faces},
          {"warnings", r.warnings}};
}

json to_json(const MatchResult& r) {
  json matches = json::array();
  for (const Match& m : r.matches) {
    matches.push_back({{"source_vertex", m.source_vertex},
                       {"target_vertex", m.target_vertex},
                       {"d_iso", m.d_iso},
                       {"outlier", m.outlier}});
  }
  const auto number = [](double x) { return std::isfinite(x) ? json(x) : json(nullptr); };
  // The calibrated model's inputs (confidence_model.h), what bench/fit_confidence.py fits on.
  json features = json::object();
  const auto feature_values = confidence_features(r).values();
  for (std::size_t k = 0; k < feature_values.size(); ++k) {
    features[std::string(kConfidenceFeatureNames[k])] = feature_values[k];
  }
  json alternatives = json::array();
  for (const ScreenedAlternative& a : r.alternatives) {
    alternatives.push_back({{"alternative", a.alternative},
                            {"refined_D_iso", a.refined_d_iso},
                            {"weighted_D_iso", a.weighted_d_iso},
                            {"screened_D_iso", number(a.screened_d_iso)},
                            {"orientation", number(a.orientation)},
                            {"area_mismatch", number(a.area_mismatch)},
                            {"chosen", a.chosen},
                            {"target_vertices", a.target_vertices}});
  }
  json restarts = json::array();
  for (const RestartRun& run : r.restarts) {
    restarts.push_back({{"alternative", run.alternative}, {"ga_seed", run.ga_seed}, {"objective", run.objective},
                        {"D_iso", run.d_iso}, {"agreement", run.agreement}});
  }
  json phi = json::array();
  for (const auto& [s, t] : r.initial_bijection) phi.push_back({{"source_vertex", s}, {"target_vertex", t}});
  json source = to_json(r.source_shape.report), target = to_json(r.target_shape.report);
  source["diameter"] = r.source_shape.diameter;
  target["diameter"] = r.target_shape.diameter;
  return {{"samples", r.samples},
          {"geodesics", r.geodesics},
          {"source", source},
          {"target", target},
          {"seed", r.seed},
          {"D_iso", r.d_iso},
          {"ga_D_iso", r.ga_d_iso},
          {"paper_ga_D_iso", r.paper_ga_d_iso},
          {"ga_fitness", r.ga_fitness},
          {"generations", r.generations},
          {"ga_stop", r.ga_stop},
          {"initial_bijection", {{"matches", phi}, {"D_iso", r.initial_bijection_d_iso},
                                 {"generations", r.initial_generations},
                                 {"source_extremities", r.source_extremities},
                                 {"target_extremities", r.target_extremities},
                                 {"alternatives_scored", r.initial_alternatives},
                                 {"chosen_alternative", r.chosen_alternative},
                                 {"screened_because_ambiguous", r.screened_because_ambiguous},
                                 {"finalists", alternatives}}},
          {"distance_scale", {{"method", r.distance_scale}, {"ratio", r.distance_scale_ratio}}},
          {"partial", {{"mode", r.partial.mode},
                       {"part", r.partial.part},
                       {"source_openness", r.partial.source_openness},
                       {"target_openness", r.partial.target_openness},
                       {"area_ratio", r.partial.area_ratio},
                       {"reason", r.partial.reason},
                       {"uncovered_vertices", r.partial.uncovered_vertices},
                       {"uncovered_share", number(r.partial.uncovered_share)},
                       {"interior_matches", r.partial.interior_matches},
                       {"gap_matches", r.partial.gap_matches},
                       {"runs_agreement", number(r.partial.runs_agreement)},
                       {"rigid_twin", r.partial.rigid_twin},
                       {"other_rigidity", number(r.partial.other_rigidity)},
                       {"replaced_matches", r.partial.replaced_matches}}},
          {"ambiguous_symmetry", r.ambiguous_symmetry},
          {"confidence", {{"reliable", r.confidence.reliable}, {"score", r.confidence.score},
                          {"probability", r.confidence.probability}, {"features", features},
                          {"reasons", r.confidence.reasons}}},
          {"restarts", {{"kept", r.kept_restart}, {"objective", r.objective}, {"runs", restarts}}},
          {"runner_up_gap", std::isinf(r.runner_up_gap) ? json(nullptr) : json(r.runner_up_gap)},
          {"orientation", {{"used", r.orientation_used},
                           {"score", std::isnan(r.orientation_score) ? json(nullptr) : json(r.orientation_score)}}},
          {"local_rigidity", number(r.local_rigidity)},
          {"surface_fit", number(r.surface_fit)},
          {"warnings", r.warnings},
          {"outliers", {{"factor", r.outlier_factor}, {"count", r.outliers}}},
          {"adaptive_sampling", {{"enabled", r.adaptive}, {"sweeps", r.adaptive_sweeps}, {"moves", r.adaptive_moves},
                                 {"candidate_rounds", r.candidate_rounds}, {"candidate_moves", r.candidate_moves},
                                 {"coarse_target", {{"used", r.coarse_target_vertices > 0},
                                                    {"vertices", r.coarse_target_vertices}}}}},
          {"times", {{"loading", r.times.loading},
                     {"geodesics", r.times.geodesics},
                     {"initial_bijection", r.times.initial_bijection},
                     {"genetic_algorithm", r.times.genetic_algorithm},
                     {"adaptive_sampling", r.times.adaptive_sampling},
                     {"total", r.times.total}}},
          {"matches", matches}};
}

json to_json(const MapEvaluation& e, bool per_match) {
  json out = {{"n_matches", e.n_matches}, {"D_iso", e.D_iso}, {"is_bijection", e.is_bijection}};
  if (e.has_ground_truth && e.n_gt_known > 0) {
    out["D_grd"] = e.D_grd;
    out["frac_err_gt_0.1"] = e.frac_err_above_0_1;
    out["n_gt_known"] = e.n_gt_known;
    json curve = json::array();
    const auto thresholds = error_curve_thresholds();
    for (std::size_t k = 0; k < thresholds.size(); ++k) curve.push_back({thresholds[k], e.curve[k]});
    out["error_fraction_curve"] = curve;
  } else {
    out["D_grd"] = nullptr;
    out["frac_err_gt_0.1"] = nullptr;
    out["n_gt_known"] = 0;
  }
  if (per_match) {
    out["d_iso"] = e.d_iso;
    if (e.has_ground_truth) {
      json errors = json::array();
      for (double x : e.errors) errors.push_back(std::isnan(x) ? json(nullptr) : json(x));
      out["errors"] = errors;
    }
  }
  return out;
}

Status write_json_file(const std::string& path, const json& j) {
  std::ofstream out(path);
  out << j.dump(2) << '\n';
  out.close();
  if (!out) return Error{ErrorCode::kIo, path + ": cannot write"};
  return Ok{};
}

}  // namespace isocorr
