#include "isocorr/correspondence.h"

#include <chrono>
#include <cmath>
#include <numeric>
#include <optional>

#include "isocorr/candidate_refinement.h"
#include "isocorr/correspondence_problem.h"
#include "isocorr/distance_scale.h"
#include "isocorr/locality_weights.h"
#include "isocorr/outliers.h"
#include "isocorr/parallel.h"
#include "isocorr/vertex_clustering.h"

namespace isocorr {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// Seeds of the two stochastic phases, derived so that changing one phase's draws never
// shifts the other's.
constexpr std::uint64_t kInitialBijectionStream = 1;
constexpr std::uint64_t kGeneticStream = 2;

// source_shape/target_shape: null when only sample sets are known (no orientation, no
// screening).
// ga_source/ga_target: the sample matrices of the GA and its polishing (the heat method's
// under GeodesicMethod::kHybrid, else the same as source/target, which choose phi).
// target/ga_target are at the matching's distance scale (distance_scale.h); plain_target and
// plain_ga_target are the same samples normalised by the target's own diameter, for the
// D_iso the result reports. target_scale: the factor between target and plain_target (for
// the screening runs, which use the target shape's own rows).
Result<MatchResult> run_ga(const SampleSet& source, const SampleSet& target, const SampleSet& ga_source,
                           const SampleSet& ga_target, const SampleSet& plain_target,
                           const SampleSet& plain_ga_target, double target_scale, const MatchOptions& options,
                           const PreparedShape* source_shape, const PreparedShape* target_shape,
                           ProgressSink* progress, const CancelToken* cancel, std::vector<std::uint32_t>& pi) {
  MatchResult result;
  result.seed = options.seed;
  result.samples = source.size();

  if (progress) progress->phase_started(Phase::kInitialBijection);
  auto t = Clock::now();
  auto phi = find_initial_bijection(source, target, options.initial,
                                    derive_seed(options.seed, kInitialBijectionStream), progress, cancel);
  if (!phi) return phi.error();
  SelectionOptions selection = options.selection;
  selection.tau = options.tau;
  selection.threads = options.threads;
  selection.adaptive_sampling = options.adaptive_sampling;
  selection.locality = options.locality;
  selection.target_scale = target_scale;
  const BijectionChoice choice = choose_bijection(source, target, phi->alternatives, selection, source_shape,
                                                  target_shape, cancel);
  if (cancel && cancel->stop_requested()) {
    return Error{cancel->cancelled() ? ErrorCode::kCancelled : ErrorCode::kDeadlineExceeded,
                 "stopped while choosing the initial bijection"};
  }
  const BijectionCandidate& chosen = phi->alternatives[choice.chosen];
  result.times.initial_bijection = since(t);
  if (progress) progress->phase_finished(Phase::kInitialBijection, result.times.initial_bijection);
  for (const SamplePair& p : chosen.pairs) {
    result.initial_bijection.emplace_back(source.vertex(p.source), target.vertex(p.target));
  }
  result.initial_bijection_d_iso = chosen.d_iso;
  result.initial_generations = phi->generations;
  result.initial_alternatives = phi->alternatives.size();
  result.chosen_alternative = choice.chosen;
  result.orientation_used = choice.orientation_used;
  result.runner_up_gap = choice.runner_up_gap;
  result.screened_because_ambiguous = choice.screened_because_ambiguous;
  for (std::size_t f = 0; f < choice.finalists.size(); ++f) {
    const std::size_t k = choice.finalists[f];
    const CandidateScore& sc = choice.scores[k];
    ScreenedAlternative a;
    a.alternative = k;
    a.refined_d_iso = sc.map_d_iso;
    a.weighted_d_iso = sc.weighted_d_iso;
    a.screened_d_iso = sc.screened_d_iso;
    a.orientation = std::isnan(sc.screened_orientation) ? sc.orientation : sc.screened_orientation;
    a.area_mismatch = std::isnan(sc.screened_area_mismatch) ? sc.area_mismatch : sc.screened_area_mismatch;
    a.chosen = k == choice.chosen;
    if (f < choice.finalist_targets.size()) a.target_vertices = choice.finalist_targets[f];
    result.alternatives.push_back(std::move(a));
  }
  result.ambiguous_symmetry = choice.runner_up_gap < selection.ambiguity_threshold;
  if (result.ambiguous_symmetry) {
    result.warnings.push_back("ambiguous: a distinct alternative map (a symmetric flip) fits almost as well "
                              "(score within " + std::to_string(static_cast<int>(100 * choice.runner_up_gap + 0.5)) +
                              "%); the map may be flipped left to right");
  }

  if (progress) {
    BijectionChoiceStats stats;
    stats.extremity_matches = chosen.pairs.size();
    stats.alternatives = phi->alternatives.size();
    stats.finalists = choice.finalists.size();
    stats.chosen = choice.chosen;
    const double o = choice.scores[choice.chosen].orientation;
    stats.orientation = std::isnan(o) ? -1.0 : o;
    stats.runner_up_gap = std::isinf(choice.runner_up_gap) ? -1.0 : choice.runner_up_gap;
    stats.ambiguous = result.ambiguous_symmetry;
    progress->bijection_chosen(stats);
  }
  if (options.landmarks_only) {
    // The extremity samples, each with its image in the map phi leads to (refined with the
    // locality weights; benchmark pairs with a wrong landmark: 9 of 21 with phi's own targets,
    // 3 with these, docs/algorithm.md), and its distortion among the landmarks (Eq. 2).
    const std::vector<std::uint32_t>& map = choice.weighted_maps[choice.chosen];
    const std::size_t k = chosen.pairs.size();
    std::vector<SamplePair> marks(k);
    for (std::size_t i = 0; i < k; ++i) marks[i] = {chosen.pairs[i].source, map[chosen.pairs[i].source]};
    for (std::size_t i = 0; i < k; ++i) {
      double sum = 0;
      for (std::size_t l = 0; l < k; ++l) {
        if (l == i) continue;
        sum += std::abs(static_cast<double>(source.distance(marks[i].source, marks[l].source)) -
                        plain_target.distance(marks[i].target, marks[l].target));
      }
      result.matches.push_back({marks[i].source, source.vertex(marks[i].source), target.vertex(marks[i].target),
                                k > 1 ? sum / static_cast<double>(k - 1) : 0.0});
      pi.push_back(marks[i].target);
    }
    result.d_iso = result.ga_d_iso = result.paper_ga_d_iso = pairs_d_iso(source, plain_target, marks);
    result.orientation_score = choice.scores[choice.chosen].orientation;  // of the map phi leads to
    if (!choice.orientation_used) {
      result.warnings.push_back("orientation unknown: a left-right mirrored map cannot be ruled out");
    }
    return result;
  }

  if (progress) progress->phase_started(Phase::kGeneticAlgorithm);
  t = Clock::now();
  const auto orientation_cost =
      choice.orientation_used
          ? orientation_mismatch_cost(*source_shape, *target_shape, chosen.pairs, selection.orientation_weight)
          : std::vector<double>{};
  CorrespondenceProblem problem(ga_source, ga_target, chosen.pairs, options.tau, orientation_cost);
  GaOptions ga = options.ga;
  ga.threads = options.threads;
  auto run = run_genetic_algorithm(problem, ga, derive_seed(options.seed, kGeneticStream),
                                   Phase::kGeneticAlgorithm, progress, cancel);
  if (!run) return run.error();
  result.times.genetic_algorithm = since(t);
  if (progress) progress->phase_finished(Phase::kGeneticAlgorithm, result.times.genetic_algorithm);
  result.generations = run->generations;
  result.ga_stop = ga_stop_name(run->stop);
  result.ga_fitness = run->best_fitness;
  pi = run->best;
  result.paper_ga_d_iso = weighted_map_d_iso(ga_source, plain_ga_target, pi, {});
  // The GA's fitness sees distances to phi only; a few assignment rounds against the whole
  // map (Eq. 2 with phi' = all matches) polish its elite (docs/algorithm.md).
  if (options.refinement_rounds > 0) {
    const auto weights = locality_weights(ga_source, options.locality);
    auto refined = refine_assignment(ga_source, ga_target, pi, orientation_cost, options.refinement_rounds, weights);
    if (!weights.empty() || problem.map_d_iso(refined) < problem.map_d_iso(pi)) pi = std::move(refined);
  }

  const auto d = per_match_d_iso(ga_source, plain_ga_target, pi);
  result.ga_target_samples = pi;
  result.matches.resize(pi.size());
  for (std::size_t i = 0; i < pi.size(); ++i) {
    result.matches[i] = {static_cast<std::uint32_t>(i), source.vertex(i), target.vertex(pi[i]), d[i]};
  }
  result.ga_d_iso = std::accumulate(d.begin(), d.end(), 0.0) / static_cast<double>(d.size());
  result.d_iso = result.ga_d_iso;
  if (!choice.orientation_used) {
    result.warnings.push_back("orientation unknown: a left-right mirrored map cannot be ruled out");
  }
  return result;
}

}  // namespace

Status validate_options(const MatchOptions& o) {
  if (o.samples < 3) return invalid_argument("samples must be at least 3, got " + std::to_string(o.samples));
  if (o.samples > 5000) return invalid_argument("samples must be at most 5000, got " + std::to_string(o.samples));
  if (!(o.tau > 0) || !std::isfinite(o.tau)) return invalid_argument("tau must be a positive number");
  if (o.ga.population != 0 && o.ga.population < 4) return invalid_argument("population must be at least 4");
  if (o.ga.max_generations == 0) return invalid_argument("max generations must be at least 1");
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

Result<MatchResult> match_sample_sets(const SampleSet& source, const SampleSet& target,
                                      const MatchOptions& options, ProgressSink* progress,
                                      const CancelToken* cancel) {
  if (Status s = validate_options(options); !s) return s.error();
  if (options.adaptive) return invalid_argument("adaptive sampling needs meshes, not only distance matrices");
  if (source.size() != target.size()) {
    return invalid_argument("source has " + std::to_string(source.size()) + " samples, target " +
                            std::to_string(target.size()));
  }
  const auto t = Clock::now();
  std::vector<std::uint32_t> pi;
  auto result = run_ga(source, target, source, target, target, target, 1.0, options, nullptr, nullptr, progress,
                       cancel, pi);
  if (!result) return result;
  result->outlier_factor = options.outlier_factor;
  result->outliers = mark_outliers(result->matches, options.outlier_factor);
  result->times.total = since(t);
  return result;
}

Result<MatchResult> match_prepared(const PreparedShape& source, const PreparedShape& target,
                                   const MatchOptions& options, ProgressSink* progress,
                                   const CancelToken* cancel, GeodesicRows* final_target_rows) {
  if (Status s = validate_options(options); !s) return s.error();
  if (source.samples.size() != target.samples.size()) {
    return invalid_argument("source has " + std::to_string(source.samples.size()) + " samples, target " +
                            std::to_string(target.samples.size()));
  }
  const bool coarse = !source.original_vertex.empty() || !target.original_vertex.empty();
  if (coarse && !options.landmarks_only) {
    return invalid_argument("a shape prepared on a coarse copy serves landmarks only");
  }
  const auto t0 = Clock::now();
  std::vector<std::uint32_t> pi;
  // Under kHybrid both shapes carry heat-method distances for the GA and adaptive sampling;
  // one without (slivers) makes both use edge paths, so that the two metrics agree.
  const bool refine = source.refinement && target.refinement;
  const SampleSet& ga_source = refine ? source.refinement->samples : source.samples;
  const SampleSet& ga_target = refine ? target.refinement->samples : target.samples;
  const GeodesicRows& target_rows = refine ? target.refinement->rows : target.rows;
  const double target_diameter = refine ? target.refinement->diameter : target.diameter;
  const DistanceSolver& target_solver = refine ? target.refinement->solver : target.solver;
  // The distance scale (distance_scale.h), decided on the shapes' own diameters and applied to
  // the refinement's as well (both diameters change with the pose alike).
  // (Areas of the part that is matched: other components, scan debris say, do not count.)
  const auto area = [](const PreparedShape& s) {
    double sum = 0;
    for (std::size_t v = 0; v < s.vertex_areas.size(); ++v) {
      if (s.graph.in_largest_component(static_cast<std::uint32_t>(v))) sum += s.vertex_areas[v];
    }
    return sum;
  };
  const double source_area = area(source), target_area = area(target);
  const ScaleChoice scale =
      choose_distance_scale(options.distance_scale, source_area, source.diameter, target_area, target.diameter);
  const bool by_area = scale.used == DistanceScale::kArea;
  double ga_scale = 1.0;
  if (by_area) {
    const double source_diameter = refine ? source.refinement->diameter : source.diameter;
    ga_scale = area_scale_ratio(source_area, source_diameter, target_area, target_diameter);
  }
  const double match_diameter = target_diameter * ga_scale;  // the target's normaliser when matching
  std::optional<SampleSet> scaled_target, scaled_ga_target;
  if (by_area) {
    scaled_target = SampleSet::from_rows(target.rows, target.samples.size(), target.diameter * scale.ratio);
    scaled_ga_target = refine ? SampleSet::from_rows(target_rows, ga_target.size(), match_diameter) : *scaled_target;
  }
  auto result = run_ga(source.samples, scaled_target ? *scaled_target : target.samples, ga_source,
                       scaled_ga_target ? *scaled_ga_target : ga_target, target.samples, ga_target, scale.ratio, options,
                       &source, &target, progress, cancel, pi);
  if (!result) return result.error();
  result->distance_scale = distance_scale_name(scale.used);
  result->distance_scale_ratio = scale.ratio;
  if (scale.fell_back) result->warnings.push_back(scale.warning);
  if (coarse) {
    // Vertex ids of the coarse copies -> the meshes' own.
    const auto original = [](const PreparedShape& s, std::uint32_t v) {
      return s.original_vertex.empty() ? v : s.original_vertex[v];
    };
    for (Match& m : result->matches) {
      m.source_vertex = original(source, m.source_vertex);
      m.target_vertex = original(target, m.target_vertex);
    }
    for (auto& [s, t] : result->initial_bijection) {
      s = original(source, s);
      t = original(target, t);
    }
    for (ScreenedAlternative& a : result->alternatives) {
      for (std::uint32_t& v : a.target_vertices) v = original(target, v);
    }
  }

  // Target rows in match order: row i belongs to the target vertex of match i.
  GeodesicRows rows(target_rows.n_vertices());
  for (std::size_t i = 0; i < pi.size(); ++i) {
    const auto src = target_rows.row(pi[i]);
    auto dst = rows.append(target_rows.source(pi[i]));
    std::copy(src.begin(), src.end(), dst.begin());
  }
  if (options.adaptive && !options.landmarks_only) {
    if (progress) progress->phase_started(Phase::kAdaptiveSampling);
    const auto t = Clock::now();
    AdaptiveSamplingOptions as_options = options.adaptive_sampling;
    as_options.threads = options.threads;
    // The GA's map lives on the N target samples: re-assign it at once onto about
    // candidate_factor x N evenly spread vertices (candidate_refinement.h), then run adaptive
    // sampling (its stages, then the final run); `adaptive_cycles` times.
    std::vector<std::uint32_t> candidates;
    if (options.candidate_factor > 0) {
      auto clusters = cluster_vertices(target.mesh, std::size_t{options.candidate_factor} * pi.size());
      if (!clusters) return clusters.error();
      candidates = std::move(clusters->original_vertex);
    }
    const auto local_weights = locality_weights(ga_source, options.locality);
    std::vector<double> stages = options.adaptive_stages;
    stages.push_back(options.locality);
    for (std::uint32_t cycle = 0; cycle < options.adaptive_cycles; ++cycle) {
      if (options.candidate_factor > 0) {
        auto refined = refine_on_candidates(ga_source, target.graph, match_diameter, rows, candidates, local_weights,
                                            options.candidate_rounds, &target_solver, options.threads, cancel);
        if (!refined) return refined.error();
        result->candidate_rounds += refined->rounds;
        result->candidate_moves += refined->moves;
      }
      for (const double sigma : stages) {
        as_options.first_sweep = result->adaptive_sweeps;
        const auto weights = sigma == options.locality ? local_weights : locality_weights(ga_source, sigma);
        auto as = adaptive_sampling(ga_source, target.graph, match_diameter, std::move(rows),
                                    as_options, progress, cancel, &target_solver, weights);
        if (!as) return as.error();
        result->adaptive_sweeps += as->sweeps;
        result->adaptive_moves += as->moves;
        rows = std::move(as->target_rows);
      }
    }
    result->times.adaptive_sampling = since(t);
    if (progress) progress->phase_finished(Phase::kAdaptiveSampling, result->times.adaptive_sampling);
    result->adaptive = true;
    // Per-match d_iso over the final map, from the source sample matrix and the new rows.
    const std::size_t n = pi.size();
    const double inv = 1.0 / target_diameter;
    double total = 0;
    for (std::size_t i = 0; i < n; ++i) {
      double sum = 0;
      for (std::size_t l = 0; l < n; ++l) {
        if (l == i) continue;
        sum += std::abs(ga_source.distance(i, l) - rows.row(i)[rows.source(l)] * inv);
      }
      result->matches[i].target_vertex = rows.source(i);
      result->matches[i].d_iso = sum / static_cast<double>(n - 1);
      total += result->matches[i].d_iso;
    }
    result->d_iso = total / static_cast<double>(n);
  }
  if (result->orientation_used && !options.landmarks_only) {
    std::vector<std::uint32_t> target_of(result->matches.size());
    for (std::size_t i = 0; i < target_of.size(); ++i) target_of[i] = result->matches[i].target_vertex;
    result->orientation_score = orientation_consistency(source.mesh, source.normals, source.samples,
                                                        target.mesh, target.normals, target_of);
    if (result->orientation_score < 0.5) {
      result->warnings.push_back("the map reverses orientation (score " + std::to_string(result->orientation_score) +
                                 "): it is probably mirrored left to right");
    }
  }
  result->outlier_factor = options.outlier_factor;
  result->outliers = mark_outliers(result->matches, options.outlier_factor);
  if (final_target_rows) *final_target_rows = std::move(rows);
  result->times.total = since(t0);
  return result;
}

std::size_t estimate_match_bytes(std::size_t source_vertices, std::size_t target_vertices,
                                 const MatchOptions& options) {
  const std::size_t n = options.samples;
  const std::size_t rows = std::max(n, kReferenceSamples);
  std::size_t per_vertex = 800 + 4 * rows + 4 * n;  // structures, sampling rows, kept rows
  if (options.geodesics != GeodesicMethod::kDijkstra && !options.landmarks_only) {
    per_vertex += 1000;  // the heat method's two Cholesky factors
    if (options.geodesics == GeodesicMethod::kHybrid) per_vertex += 4 * n;  // its rows at the samples
  }
  // The re-assignment onto candidates keeps the moved matches' previous target rows (up to N).
  const std::size_t candidates = options.adaptive && options.candidate_factor > 0 && !options.landmarks_only
                                     ? target_vertices * 4 * n
                                     : 0;
  const std::size_t population = options.ga.population != 0 ? options.ga.population : 10 * n;
  const std::size_t ga = options.landmarks_only ? 0 : 8 * population * n;
  const std::size_t matrices = 4 * 4 * n * n;  // two sample matrices and the GA's problem copies
  return (source_vertices + target_vertices) * per_vertex + candidates + ga + matrices + (std::size_t{24} << 20);
}

Result<std::pair<PreparedShape, PreparedShape>> prepare_pair(TriangleMesh source, TriangleMesh target,
                                                             std::size_t n_samples, unsigned threads,
                                                             ProgressSink* progress,
                                                             const CancelToken* cancel,
                                                             GeodesicMethod method, bool landmarks) {
  if (progress) progress->phase_started(Phase::kGeodesics);
  const auto t = Clock::now();
  std::optional<Result<PreparedShape>> prepared[2];
  TriangleMesh* meshes[2] = {&source, &target};
  parallel_for(2, threads == 0 ? 2 : std::min(threads, 2u), [&](std::size_t b, std::size_t e) {
    for (std::size_t k = b; k < e; ++k) {
      // Landmarks use only the distances that choose phi: hybrid's heat part would go unused.
      const GeodesicMethod m = landmarks && method == GeodesicMethod::kHybrid ? GeodesicMethod::kDijkstra : method;
      prepared[k].emplace(landmarks ? prepare_landmark_shape(std::move(*meshes[k]), n_samples, cancel, m)
                                    : prepare_shape(std::move(*meshes[k]), n_samples, cancel, m));
    }
  });
  for (int k = 0; k < 2; ++k) {
    if (!*prepared[k]) {
      Error e = prepared[k]->error();
      e.message = std::string(k == 0 ? "source: " : "target: ") + e.message;
      return e;
    }
  }
  if (progress) progress->phase_finished(Phase::kGeodesics, since(t));
  return std::make_pair(std::move(prepared[0]->value()), std::move(prepared[1]->value()));
}

Result<MatchResult> match_meshes(TriangleMesh source, TriangleMesh target, const MatchOptions& options,
                                 ProgressSink* progress, const CancelToken* cancel) {
  if (Status s = validate_options(options); !s) return s.error();
  const auto t = Clock::now();
  auto pair = prepare_pair(std::move(source), std::move(target), options.samples, options.threads,
                           progress, cancel, options.geodesics, options.landmarks_only);
  if (!pair) return pair.error();
  const double geodesics = since(t);
  auto result = match_prepared(pair->first, pair->second, options, progress, cancel);
  if (!result) return result.error();
  result->times.geodesics = geodesics;
  result->times.total += geodesics;
  return result;
}

}  // namespace isocorr
