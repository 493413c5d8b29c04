#include "isocorr/result_conversion.h"

#include <cmath>
#include <limits>

namespace isocorr {
namespace {

void to_proto(const MatchedShape& s, v1::MeshSummary& out) {
  out.set_vertices(s.report.n_vertices);
  out.set_faces(s.report.n_faces);
  out.set_components(s.report.n_components);
  out.set_largest_component_vertices(s.report.largest_component_size);
  out.set_unreferenced_vertices(s.report.unreferenced_vertices);
  out.set_boundary_edges(s.report.boundary_edges);
  out.set_nonmanifold_edges(s.report.nonmanifold_edges);
  out.set_zero_area_faces(s.report.zero_area_faces);
  for (const auto& w : s.report.warnings) out.add_warnings(w);
  out.set_diameter(s.diameter);
}

MatchedShape from_proto(const v1::MeshSummary& s) {
  MatchedShape out;
  out.report.n_vertices = s.vertices();
  out.report.n_faces = s.faces();
  out.report.n_components = s.components();
  out.report.largest_component_size = s.largest_component_vertices();
  out.report.unreferenced_vertices = s.unreferenced_vertices();
  out.report.boundary_edges = s.boundary_edges();
  out.report.nonmanifold_edges = s.nonmanifold_edges();
  out.report.zero_area_faces = s.zero_area_faces();
  out.report.warnings.assign(s.warnings().begin(), s.warnings().end());
  out.diameter = s.diameter();
  return out;
}

}  // namespace

v1::JobResult to_proto(const MatchResult& r) {
  v1::JobResult out;
  for (const Match& m : r.matches) {
    auto* p = out.add_matches();
    p->set_source_vertex(m.source_vertex);
    p->set_target_vertex(m.target_vertex);
    p->set_d_iso(m.d_iso);
    p->set_outlier(m.outlier);
  }
  for (const std::uint32_t j : r.ga_target_samples) out.add_ga_target_samples(j);
  out.set_d_iso(r.d_iso);
  out.set_ga_d_iso(r.ga_d_iso);
  out.set_paper_ga_d_iso(r.paper_ga_d_iso);
  for (const auto& [s, t] : r.initial_bijection) {
    auto* p = out.add_initial_bijection();
    p->set_source_vertex(s);
    p->set_target_vertex(t);
  }
  out.set_initial_bijection_d_iso(r.initial_bijection_d_iso);
  out.set_initial_generations(r.initial_generations);
  out.set_source_extremities(r.source_extremities);
  out.set_target_extremities(r.target_extremities);
  out.set_alternatives_scored(static_cast<std::uint32_t>(r.initial_alternatives));
  out.set_chosen_alternative(static_cast<std::uint32_t>(r.chosen_alternative));
  out.set_orientation_used(r.orientation_used);
  out.set_ambiguous_symmetry(r.ambiguous_symmetry);
  out.set_runner_up_gap(std::isfinite(r.runner_up_gap) ? r.runner_up_gap : -1.0);
  out.set_screened_because_ambiguous(r.screened_because_ambiguous);
  for (const ScreenedAlternative& a : r.alternatives) {
    auto* p = out.add_finalists();
    p->set_alternative(static_cast<std::uint32_t>(a.alternative));
    p->set_refined_d_iso(a.refined_d_iso);
    p->set_weighted_d_iso(a.weighted_d_iso);
    p->set_screened_d_iso(a.screened_d_iso);
    p->set_orientation(a.orientation);
    p->set_area_mismatch(a.area_mismatch);
    p->set_chosen(a.chosen);
    for (const std::uint32_t v : a.target_vertices) p->add_target_vertices(v);
  }
  out.set_orientation_score(std::isnan(r.orientation_score) ? -1.0 : r.orientation_score);
  for (const auto& w : r.warnings) out.add_warnings(w);
  out.set_generations(r.generations);
  out.set_ga_stop(r.ga_stop);
  out.set_ga_fitness(r.ga_fitness);
  out.set_adaptive(r.adaptive);
  out.set_adaptive_sweeps(r.adaptive_sweeps);
  out.set_adaptive_moves(r.adaptive_moves);
  out.set_candidate_rounds(r.candidate_rounds);
  out.set_candidate_moves(r.candidate_moves);
  out.set_coarse_target_vertices(static_cast<std::uint32_t>(r.coarse_target_vertices));
  out.set_local_rigidity(std::isnan(r.local_rigidity) ? -1.0 : r.local_rigidity);
  out.set_surface_fit(std::isnan(r.surface_fit) ? -1.0 : r.surface_fit);
  out.set_distance_scale(r.distance_scale);
  out.set_distance_scale_ratio(r.distance_scale_ratio);
  out.set_geodesics(r.geodesics);
  to_proto(r.source_shape, *out.mutable_source_shape());
  to_proto(r.target_shape, *out.mutable_target_shape());
  out.set_seed(r.seed);
  out.set_samples(static_cast<std::uint32_t>(r.samples));
  out.set_outlier_factor(r.outlier_factor);
  out.set_outliers(static_cast<std::uint32_t>(r.outliers));
  auto* partial = out.mutable_partial();
  partial->set_mode(r.partial.mode);
  partial->set_part(r.partial.part);
  partial->set_source_openness(r.partial.source_openness);
  partial->set_target_openness(r.partial.target_openness);
  partial->set_area_ratio(r.partial.area_ratio);
  partial->set_reason(r.partial.reason);
  for (const std::uint32_t v : r.partial.uncovered_vertices) partial->add_uncovered_vertices(v);
  partial->set_runs_agreement(r.partial.runs_agreement);
  partial->set_uncovered_share(r.partial.uncovered_share);
  partial->set_interior_matches(r.partial.interior_matches);
  partial->set_gap_matches(r.partial.gap_matches);
  partial->set_rigid_twin(r.partial.rigid_twin);
  partial->set_other_rigidity(r.partial.other_rigidity);
  partial->set_replaced_matches(r.partial.replaced_matches);
  for (const RestartRun& run : r.restarts) {
    auto* p = out.add_restarts();
    p->set_alternative(static_cast<std::uint32_t>(run.alternative));
    p->set_ga_seed(run.ga_seed);
    p->set_objective(run.objective);
    p->set_d_iso(run.d_iso);
    p->set_agreement(run.agreement);
  }
  out.set_kept_restart(static_cast<std::uint32_t>(r.kept_restart));
  out.set_objective(r.objective);
  out.mutable_confidence()->set_reliable(r.confidence.reliable);
  out.mutable_confidence()->set_score(r.confidence.score);
  out.mutable_confidence()->set_probability(r.confidence.probability);
  for (const auto& reason : r.confidence.reasons) out.mutable_confidence()->add_reasons(reason);
  auto* t = out.mutable_times();
  t->set_loading(r.times.loading);
  t->set_geodesics(r.times.geodesics);
  t->set_initial_bijection(r.times.initial_bijection);
  t->set_genetic_algorithm(r.times.genetic_algorithm);
  t->set_adaptive_sampling(r.times.adaptive_sampling);
  t->set_total(r.times.total);
  return out;
}

MatchResult from_proto(const v1::JobResult& r) {
  MatchResult out;
  for (int i = 0; i < r.matches_size(); ++i) {
    const auto& m = r.matches(i);
    out.matches.push_back({static_cast<std::uint32_t>(i), m.source_vertex(), m.target_vertex(), m.d_iso(), m.outlier()});
  }
  out.ga_target_samples.assign(r.ga_target_samples().begin(), r.ga_target_samples().end());
  out.d_iso = r.d_iso();
  out.ga_d_iso = r.ga_d_iso();
  out.paper_ga_d_iso = r.paper_ga_d_iso();
  for (const auto& m : r.initial_bijection()) out.initial_bijection.emplace_back(m.source_vertex(), m.target_vertex());
  out.initial_bijection_d_iso = r.initial_bijection_d_iso();
  out.initial_generations = r.initial_generations();
  out.source_extremities = r.source_extremities();
  out.target_extremities = r.target_extremities();
  out.initial_alternatives = r.alternatives_scored();
  out.chosen_alternative = r.chosen_alternative();
  out.orientation_used = r.has_orientation_used() ? r.orientation_used() : r.orientation_score() >= 0;
  out.ambiguous_symmetry = r.ambiguous_symmetry();
  // Unknown (an older daemon) is reported like "nothing came close": the JSON shows null.
  out.runner_up_gap = r.has_runner_up_gap() && r.runner_up_gap() >= 0 ? r.runner_up_gap()
                                                                      : std::numeric_limits<double>::infinity();
  out.screened_because_ambiguous = r.screened_because_ambiguous();
  for (const auto& a : r.finalists()) {
    ScreenedAlternative s;
    s.alternative = a.alternative();
    s.refined_d_iso = a.refined_d_iso();
    s.weighted_d_iso = a.weighted_d_iso();
    s.screened_d_iso = a.screened_d_iso();
    s.orientation = a.orientation();
    s.area_mismatch = a.area_mismatch();
    s.chosen = a.chosen();
    s.target_vertices.assign(a.target_vertices().begin(), a.target_vertices().end());
    out.alternatives.push_back(std::move(s));
  }
  out.orientation_score = r.orientation_score() >= 0 ? r.orientation_score() : std::numeric_limits<double>::quiet_NaN();
  out.warnings.assign(r.warnings().begin(), r.warnings().end());
  out.generations = r.generations();
  out.ga_stop = r.ga_stop();
  out.ga_fitness = r.ga_fitness();
  out.adaptive = r.has_adaptive() ? r.adaptive() : r.adaptive_sweeps() > 0;
  out.adaptive_sweeps = r.adaptive_sweeps();
  out.adaptive_moves = r.adaptive_moves();
  out.candidate_rounds = r.candidate_rounds();
  out.candidate_moves = r.candidate_moves();
  out.coarse_target_vertices = r.coarse_target_vertices();
  out.local_rigidity = r.has_local_rigidity() && r.local_rigidity() >= 0 ? r.local_rigidity()
                                                                       : std::numeric_limits<double>::quiet_NaN();
  out.surface_fit = r.has_surface_fit() && r.surface_fit() >= 0 ? r.surface_fit() : std::numeric_limits<double>::quiet_NaN();
  if (!r.distance_scale().empty()) out.distance_scale = r.distance_scale();
  out.distance_scale_ratio = r.distance_scale_ratio() > 0 ? r.distance_scale_ratio() : 1.0;
  out.geodesics = r.geodesics();
  out.source_shape = from_proto(r.source_shape());
  out.target_shape = from_proto(r.target_shape());
  out.seed = r.seed();
  out.samples = r.samples();
  out.outlier_factor = r.outlier_factor();
  out.outliers = r.outliers();
  if (r.has_partial()) {
    const auto& p = r.partial();
    if (!p.mode().empty()) out.partial.mode = p.mode();
    if (!p.part().empty()) out.partial.part = p.part();
    out.partial.source_openness = p.source_openness();
    out.partial.target_openness = p.target_openness();
    out.partial.area_ratio = p.area_ratio();
    out.partial.reason = p.reason();
    out.partial.uncovered_vertices.assign(p.uncovered_vertices().begin(), p.uncovered_vertices().end());
    out.partial.runs_agreement = p.runs_agreement();
    out.partial.uncovered_share = p.uncovered_share();
    out.partial.interior_matches = p.interior_matches();
    out.partial.gap_matches = p.gap_matches();
    if (!p.rigid_twin().empty()) out.partial.rigid_twin = p.rigid_twin();
    out.partial.other_rigidity = p.other_rigidity();
    out.partial.replaced_matches = p.replaced_matches();
  }
  for (const auto& run : r.restarts()) {
    out.restarts.push_back({run.alternative(), run.ga_seed(), run.objective(), run.d_iso(), run.agreement()});
  }
  out.kept_restart = r.kept_restart();
  out.objective = r.objective();
  if (r.has_confidence()) {
    out.confidence.reliable = r.confidence().reliable();
    out.confidence.score = r.confidence().score();
    out.confidence.probability = r.confidence().probability();
    out.confidence.reasons.assign(r.confidence().reasons().begin(), r.confidence().reasons().end());
  } else {
    out.confidence = {.reliable = false,
                      .score = 0.0,
                      .probability = 0.0,
                      .reasons = {"the server did not assess the result's confidence (an older daemon)"}};
  }
  out.times.loading = r.times().loading();
  out.times.geodesics = r.times().geodesics();
  out.times.initial_bijection = r.times().initial_bijection();
  out.times.genetic_algorithm = r.times().genetic_algorithm();
  out.times.adaptive_sampling = r.times().adaptive_sampling();
  out.times.total = r.times().total();
  return out;
}

}  // namespace isocorr
