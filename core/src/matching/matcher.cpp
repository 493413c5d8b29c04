#include "isocorr/matching/matcher.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>

#include "isocorr/matching/candidate_refinement.h"
#include "isocorr/matching/confidence.h"
#include "isocorr/matching/correspondence_problem.h"
#include "isocorr/descriptors/disk_area_profile.h"
#include "isocorr/matching/locality_weights.h"
#include "isocorr/descriptors/orientation.h"
#include "isocorr/matching/outliers.h"
#include "isocorr/util/parallel.h"
#include "isocorr/util/random.h"
#include "isocorr/mesh/vertex_clustering.h"

namespace isocorr {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// Seeds of the two stochastic stages, derived so that changing one stage's draws never
// shifts the other's.
constexpr std::uint64_t kInitialBijectionStream = 1;
constexpr std::uint64_t kGeneticStream = 2;
constexpr std::uint64_t kRestartStream = 3;  // restart r >= 1: derive_seed(derive_seed(seed, 3), r)

// Matches whose target vertices lie within this distance (normalised by the target's diameter)
// count as agreeing between two restarts.
constexpr double kAgreementRadius = 0.05;

// Surface area of the part that is matched: other components (scan debris, say) do not count.
double matched_area(const PreparedShape& s) {
  double sum = 0;
  for (std::size_t v = 0; v < s.vertex_areas.size(); ++v) {
    if (s.graph.in_largest_component(static_cast<std::uint32_t>(v))) sum += s.vertex_areas[v];
  }
  return sum;
}

// The whole's own samples that no match lies near, given the rows of the final matches on the
// whole (match order): a sample is uncovered when its distance to the nearest match exceeds
// 1.5 x the median distance between neighbouring matches. O(N^2).
std::vector<std::uint32_t> uncovered_samples(const SampleSet& whole, const GeodesicRows& rows) {
  const std::size_t n = rows.n_rows();
  std::vector<std::uint32_t> out;
  if (n < 2) return out;
  std::vector<float> spacing(n, kUnreachable);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t l = 0; l < n; ++l) {
      if (l != i) spacing[i] = std::min(spacing[i], rows.row(i)[rows.source(l)]);
    }
  }
  std::nth_element(spacing.begin(), spacing.begin() + static_cast<std::ptrdiff_t>(n / 2), spacing.end());
  const float radius = 1.5f * spacing[n / 2];
  for (std::uint32_t v : whole.vertices()) {
    float nearest = kUnreachable;
    for (std::size_t i = 0; i < n; ++i) nearest = std::min(nearest, rows.row(i)[v]);
    if (nearest > radius) out.push_back(v);
  }
  return out;
}

Error stop_error(const CancelToken& cancel, const char* where) {
  return Error{cancel.cancelled() ? ErrorCode::kCancelled : ErrorCode::kDeadlineExceeded, where};
}

}  // namespace

Result<MatchSpace> MatchSpace::of_shapes(const PreparedShape& source, const PreparedShape& target,
                                         const MatchOptions& options) {
  if (source.samples.size() > target.samples.size()) {
    return invalid_argument("source has " + std::to_string(source.samples.size()) + " samples, target " +
                            std::to_string(target.samples.size()));
  }
  MatchSpace s;
  s.source_shape_ = &source;
  s.target_shape_ = &target;
  s.coarse_ = !source.original_vertex.empty() || !target.original_vertex.empty();
  if (s.coarse_ && !options.landmarks_only) return invalid_argument("a shape prepared on a coarse copy serves landmarks only");
  // Under kHybrid both shapes carry heat-method distances for the GA and adaptive sampling;
  // one without (slivers) makes both use edge paths, so that the two metrics agree.
  s.refined_ = source.refinement && target.refinement;
  s.source_ = &source.samples;
  s.target_ = &target.samples;
  s.ga_source_ = s.refined_ ? &source.refinement->samples : &source.samples;
  s.ga_target_ = s.refined_ ? &target.refinement->samples : &target.samples;
  // The distance scale (distance_scale.h), decided on the shapes' own diameters and applied to
  // the refinement's as well (both diameters change with the pose alike).
  const double source_area = matched_area(source), target_area = matched_area(target);
  // A coarse copy (landmarks of a large mesh) may open small holes the mesh does not have: a
  // shape whose own mesh has no boundary (its report) is closed.
  const auto openness = [&](const PreparedShape& shape) {
    if (options.partial == PartialMode::kOff) return SurfaceOpenness{};
    if (!shape.original_vertex.empty() && shape.report.boundary_edges == 0) return SurfaceOpenness{};
    return surface_openness(shape.mesh, shape.graph);
  };
  const SurfaceOpenness source_open = openness(source), target_open = openness(target);
  s.partiality_ = detect_partiality(source_open, target_open, options.partial);
  if (source.samples.size() != target.samples.size() && s.partiality_.part != PartSide::kSource) {
    return invalid_argument("source has " + std::to_string(source.samples.size()) + " samples, target " +
                            std::to_string(target.samples.size()) + " (more only for a part onto its whole)");
  }
  if (s.partiality_.part == PartSide::kNone) {
    s.scale_ = choose_distance_scale(options.distance_scale, source_area, source.diameter, target_area, target.diameter);
  } else {
    s.scale_ = choose_partial_scale(source_area, source.diameter, target_area, target.diameter, s.partiality_.area_ratio);
  }
  if (s.scale_.used == DistanceScale::kUnits && s.partiality_.part == PartSide::kSource) {
    // Profiles of a part and its whole (match_context.h): disks of the same radius in mesh
    // units on both (the part's diameter is not the whole's).
    s.profile_diameter_ = target.diameter * s.scale_.ratio;
    s.target_profiles_ = std::make_shared<const std::vector<float>>(
        disk_area_profiles(target.vertex_areas, target.rows, s.profile_diameter_));
  }
  double ga_scale = 1.0;
  if (s.scale_.used == DistanceScale::kArea) {
    ga_scale = area_scale_ratio(source_area, s.ga_source_diameter(), target_area, s.ga_target_diameter());
  } else if (s.scale_.used == DistanceScale::kUnits) {
    ga_scale = s.ga_source_diameter() / s.ga_target_diameter();
  }
  s.match_diameter_ = s.ga_target_diameter() * ga_scale;
  if (s.scale_.used != DistanceScale::kDiameter) {
    s.scaled_target_ = SampleSet::from_rows(target.rows, target.samples.size(), target.diameter * s.scale_.ratio);
    s.scaled_ga_target_ = s.refined_ ? SampleSet::from_rows(s.ga_target_rows(), s.ga_target_->size(), s.match_diameter_)
                                     : *s.scaled_target_;
  }
  return s;
}

Result<MatchSpace> MatchSpace::of_sample_sets(const SampleSet& source, const SampleSet& target) {
  if (source.size() != target.size()) {
    return invalid_argument("source has " + std::to_string(source.size()) + " samples, target " +
                            std::to_string(target.size()));
  }
  MatchSpace s;
  s.source_ = s.ga_source_ = &source;
  s.target_ = s.ga_target_ = &target;
  return s;
}

const GeodesicRows& MatchSpace::ga_source_rows() const {
  return refined_ ? source_shape_->refinement->rows : source_shape_->rows;
}
const GeodesicRows& MatchSpace::ga_target_rows() const {
  return refined_ ? target_shape_->refinement->rows : target_shape_->rows;
}
double MatchSpace::ga_source_diameter() const {
  return refined_ ? source_shape_->refinement->diameter : source_shape_->diameter;
}
double MatchSpace::ga_target_diameter() const {
  return refined_ ? target_shape_->refinement->diameter : target_shape_->diameter;
}
const DistanceSolver& MatchSpace::target_solver() const {
  return refined_ ? target_shape_->refinement->solver : target_shape_->solver;
}
std::uint32_t MatchSpace::source_vertex_id(std::uint32_t v) const {
  return source_shape_ && !source_shape_->original_vertex.empty() ? source_shape_->original_vertex[v] : v;
}
std::uint32_t MatchSpace::target_vertex_id(std::uint32_t v) const {
  return target_shape_ && !target_shape_->original_vertex.empty() ? target_shape_->original_vertex[v] : v;
}

Matcher::Matcher(MatchSpace space, MatchOptions options) : space_(std::move(space)), options_(std::move(options)) {
  context_.threads = options_.threads;
  context_.tau = options_.tau;
  context_.locality = options_.locality;
  context_.target_scale = space_.scale().ratio;
  context_.target_profiles = space_.target_profiles();
  context_.profile_diameter = space_.profile_diameter();
}

Result<Matcher> Matcher::create(const PreparedShape& source, const PreparedShape& target, MatchOptions options) {
  if (Status s = validate_options(options); !s) return s.error();
  auto space = MatchSpace::of_shapes(source, target, options);
  if (!space) return space.error();
  const Partiality as_asked = space->partiality();
  const bool swap = as_asked.part == PartSide::kTarget;
  if (swap) {
    // The target is the part: the match runs from the part onto the whole, and the result is
    // turned back to the caller's direction (to_caller_direction).
    auto swapped = MatchSpace::of_shapes(target, source, options);
    if (!swapped) return swapped.error();
    space = std::move(swapped);
  }
  // A part onto its whole: the whole sampled at the part's spacing (paper Sec. 7.5.2), so that
  // the part's N samples have their images among its M samples and the rest stay unmatched.
  std::shared_ptr<const PreparedShape> whole;
  double seconds = 0;
  const std::size_t n = space->source().size();
  const std::size_t m = whole_samples_for(space->partiality(), n);
  if (m > n && !options.landmarks_only && space->target_shape()) {
    const auto t = Clock::now();
    auto prepared = prepare_shape(space->target_shape()->mesh, m, nullptr, options.geodesics);
    if (!prepared) return prepared.error();
    whole = std::make_shared<const PreparedShape>(std::move(*prepared));
    seconds = since(t);
    auto resampled = MatchSpace::of_shapes(*space->source_shape(), *whole, options);
    if (!resampled) return resampled.error();
    space = std::move(resampled);
  }
  Matcher matcher(std::move(*space), std::move(options));
  matcher.swapped_ = swap;
  matcher.caller_partiality_ = as_asked;
  matcher.whole_ = std::move(whole);
  matcher.resample_seconds_ = seconds;
  return matcher;
}

std::size_t whole_samples_for(const Partiality& partiality, std::size_t n) {
  if (partiality.part == PartSide::kNone || !(partiality.area_ratio > 0)) return n;
  if (partiality.area_ratio >= kResampleAbove) return n;
  const double m = std::round(static_cast<double>(n) / partiality.area_ratio);
  return static_cast<std::size_t>(std::clamp(m, static_cast<double>(n), static_cast<double>(kMaxWholeSamples * n)));
}

Result<Matcher> Matcher::create(const SampleSet& source, const SampleSet& target, MatchOptions options) {
  if (Status s = validate_options(options); !s) return s.error();
  if (options.adaptive) return invalid_argument("adaptive sampling needs meshes, not only distance matrices");
  auto space = MatchSpace::of_sample_sets(source, target);
  if (!space) return space.error();
  return Matcher(std::move(*space), std::move(options));
}

Result<InitialStage> Matcher::initial_bijection(MatchResult& result, ProgressSink* progress,
                                                const CancelToken* cancel) const {
  const SampleSet& source = space_.source();
  const SampleSet& target = space_.target();
  if (progress) progress->phase_started(Phase::kInitialBijection);
  const auto t = Clock::now();
  auto phi = find_initial_bijection(source, target, options_.initial,
                                    derive_seed(options_.seed, kInitialBijectionStream), progress, cancel);
  if (!phi) return phi.error();
  InitialStage stage{std::move(*phi), {}};
  stage.choice = choose_bijection(source, target, stage.phi.alternatives, options_.selection, context_,
                                  options_.adaptive_sampling, space_.source_shape(), space_.target_shape(), cancel);
  if (cancel && cancel->stop_requested()) return stop_error(*cancel, "stopped while choosing the initial bijection");
  const BijectionChoice& choice = stage.choice;
  const BijectionCandidate& chosen = stage.chosen();
  result.times.initial_bijection = since(t);
  if (progress) progress->phase_finished(Phase::kInitialBijection, result.times.initial_bijection);
  result.initial_generations = stage.phi.generations;
  result.source_extremities = static_cast<std::uint32_t>(stage.phi.source_extremities.size());
  result.target_extremities = static_cast<std::uint32_t>(stage.phi.target_extremities.size());
  result.initial_alternatives = stage.phi.alternatives.size();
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
    if (f < choice.finalist_targets.size()) a.target_vertices = choice.finalist_targets[f];
    result.alternatives.push_back(std::move(a));
  }
  select_alternative(stage, result);
  result.ambiguous_symmetry = choice.runner_up_gap < options_.selection.ambiguity_threshold;
  if (result.ambiguous_symmetry) {
    result.warnings.push_back("ambiguous: a distinct alternative map (a symmetric flip) fits almost as well "
                              "(score within " + std::to_string(static_cast<int>(100 * choice.runner_up_gap + 0.5)) +
                              "%); the map may be flipped left to right");
  }
  if (progress) {
    BijectionChoiceStats stats;
    stats.extremity_matches = chosen.pairs.size();
    stats.alternatives = stage.phi.alternatives.size();
    stats.finalists = choice.finalists.size();
    stats.chosen = choice.chosen;
    const double o = choice.scores[choice.chosen].orientation;
    stats.orientation = std::isnan(o) ? -1.0 : o;
    stats.runner_up_gap = std::isinf(choice.runner_up_gap) ? -1.0 : choice.runner_up_gap;
    stats.ambiguous = result.ambiguous_symmetry;
    progress->bijection_chosen(stats);
  }
  return stage;
}

std::vector<std::uint32_t> Matcher::landmarks(const InitialStage& initial, MatchResult& result) const {
  // The extremity samples, each with its image in the map phi leads to (refined with the
  // locality weights), and its distortion among the landmarks (Eq. 2).
  const SampleSet& source = space_.source();
  const SampleSet& target = space_.target();
  const BijectionChoice& choice = initial.choice;
  const BijectionCandidate& chosen = initial.chosen();
  const std::vector<std::uint32_t>& map = choice.weighted_maps[choice.chosen];
  const std::size_t k = chosen.pairs.size();
  std::vector<SamplePair> marks(k);
  std::vector<std::uint32_t> pi;
  for (std::size_t i = 0; i < k; ++i) marks[i] = {chosen.pairs[i].source, map[chosen.pairs[i].source]};
  for (std::size_t i = 0; i < k; ++i) {
    double sum = 0;
    for (std::size_t l = 0; l < k; ++l) {
      if (l == i) continue;
      sum += std::abs(static_cast<double>(source.distance(marks[i].source, marks[l].source)) -
                      space_.plain_target().distance(marks[i].target, marks[l].target));
    }
    result.matches.push_back({marks[i].source, source.vertex(marks[i].source), target.vertex(marks[i].target),
                              k > 1 ? sum / static_cast<double>(k - 1) : 0.0});
    pi.push_back(marks[i].target);
  }
  result.d_iso = result.ga_d_iso = result.paper_ga_d_iso = pairs_d_iso(source, space_.plain_target(), marks);
  result.orientation_score = choice.scores[choice.chosen].orientation;  // of the map phi leads to
  if (!choice.orientation_used) {
    result.warnings.push_back("orientation unknown: a left-right mirrored map cannot be ruled out");
  }
  return pi;
}

Result<std::vector<std::uint32_t>> Matcher::genetic_algorithm(const InitialStage& initial, MatchResult& result,
                                                              ProgressSink* progress,
                                                              const CancelToken* cancel) const {
  return genetic_algorithm(initial, result, progress, cancel, derive_seed(options_.seed, kGeneticStream));
}

Result<std::vector<std::uint32_t>> Matcher::genetic_algorithm(const InitialStage& initial, MatchResult& result,
                                                              ProgressSink* progress, const CancelToken* cancel,
                                                              std::uint64_t seed) const {
  const SampleSet& ga_source = space_.ga_source();
  const SampleSet& ga_target = space_.ga_target();
  const BijectionChoice& choice = initial.choice;
  const BijectionCandidate& chosen = initial.chosen();
  if (progress) progress->phase_started(Phase::kGeneticAlgorithm);
  const auto t = Clock::now();
  const auto orientation_cost =
      choice.orientation_used ? orientation_mismatch_cost(*space_.source_shape(), *space_.target_shape(), chosen.pairs,
                                                          options_.selection.orientation_weight)
                              : std::vector<double>{};
  CorrespondenceProblem problem(ga_source, ga_target, chosen.pairs, context_.tau, orientation_cost);
  // A larger whole adds dummy genes, not chromosomes: the population stays 10 N.
  GaOptions ga = options_.ga;
  ga.max_generations = ga_generations(options_);
  if (ga.population == 0 && problem.size() > problem.matches()) ga.population = 10 * problem.matches();
  auto run = run_genetic_algorithm(problem, ga, seed, context_.threads,
                                   Phase::kGeneticAlgorithm, progress, cancel);
  if (!run) return run.error();
  result.times.genetic_algorithm = since(t);
  if (progress) progress->phase_finished(Phase::kGeneticAlgorithm, result.times.genetic_algorithm);
  result.generations = run->generations;
  result.ga_stop = ga_stop_name(run->stop);
  result.ga_fitness = run->best_fitness;
  std::vector<std::uint32_t> pi(run->best.begin(), run->best.begin() + static_cast<std::ptrdiff_t>(problem.matches()));
  result.paper_ga_d_iso = weighted_map_d_iso(ga_source, space_.reported_ga_target(), pi, {});
  // The GA's fitness sees distances to phi only; a few assignment rounds against the whole
  // map (Eq. 2 with phi' = all matches) polish its elite (docs/algorithm.md).
  if (options_.refinement_rounds > 0) {
    const auto weights = locality_weights(ga_source, context_.locality);
    auto refined = refine_assignment(ga_source, ga_target, pi, orientation_cost, options_.refinement_rounds, weights);
    if (!weights.empty() || problem.map_d_iso(refined) < problem.map_d_iso(pi)) pi = std::move(refined);
  }
  const auto d = per_match_d_iso(ga_source, space_.reported_ga_target(), pi);
  result.ga_target_samples = pi;
  result.matches.resize(pi.size());
  for (std::size_t i = 0; i < pi.size(); ++i) {
    result.matches[i] = {static_cast<std::uint32_t>(i), space_.source().vertex(i), space_.target().vertex(pi[i]), d[i]};
  }
  result.ga_d_iso = std::accumulate(d.begin(), d.end(), 0.0) / static_cast<double>(d.size());
  result.d_iso = result.ga_d_iso;
  if (!choice.orientation_used) {
    result.warnings.push_back("orientation unknown: a left-right mirrored map cannot be ruled out");
  }
  return pi;
}

Result<GeodesicRows> Matcher::adaptive(GeodesicRows rows, MatchResult& result, ProgressSink* progress,
                                       const CancelToken* cancel) const {
  return adaptive(std::move(rows), result, progress, cancel, options_.adaptive_cycles, 0);
}

Result<GeodesicRows> Matcher::adaptive(GeodesicRows rows, MatchResult& result, ProgressSink* progress,
                                       const CancelToken* cancel, std::uint32_t cycles,
                                       std::uint32_t max_sweeps) const {
  if (!space_.target_shape()) return invalid_argument("adaptive sampling needs meshes, not only distance matrices");
  const PreparedShape& target = *space_.target_shape();
  const SampleSet& ga_source = space_.ga_source();
  const double match_diameter = space_.match_diameter();
  if (progress) progress->phase_started(Phase::kAdaptiveSampling);
  const auto t = Clock::now();
  AdaptiveSamplingOptions as_options = options_.adaptive_sampling;
  if (max_sweeps > 0) as_options.max_sweeps = std::min(as_options.max_sweeps, max_sweeps);
  const std::size_t n = rows.n_rows();
  // The GA's map lives on the N target samples: re-assign it at once onto about
  // candidate_factor x N evenly spread vertices (candidate_refinement.h), then run adaptive
  // sampling (its stages, then the final run); `adaptive_cycles` times.
  std::vector<std::uint32_t> candidates;
  if (options_.candidate_factor > 0) {
    auto clusters = cluster_vertices(target.mesh, std::size_t{options_.candidate_factor} * n);
    if (!clusters) return clusters.error();
    candidates = std::move(clusters->original_vertex);
  }
  const auto local_weights = locality_weights(ga_source, context_.locality);
  // Re-assignment and adaptive sampling come back to vertices they left (a fifth to a quarter
  // of their rows on the benchmark pairs): rows kept by vertex, up to N of them (one row set
  // more).
  const DistanceSolver solver = space_.target_solver().cached(n);
  std::vector<double> stages = options_.adaptive_stages;
  stages.push_back(context_.locality);
  for (std::uint32_t cycle = 0; cycle < cycles; ++cycle) {
    if (options_.candidate_factor > 0) {
      auto refined = refine_on_candidates(ga_source, target.graph, match_diameter, rows, candidates, local_weights,
                                          options_.candidate_rounds, &solver, context_.threads, cancel);
      if (!refined) return refined.error();
      result.candidate_rounds += refined->rounds;
      result.candidate_moves += refined->moves;
    }
    for (const double sigma : stages) {
      as_options.first_sweep = result.adaptive_sweeps;
      const auto weights = sigma == context_.locality ? local_weights : locality_weights(ga_source, sigma);
      auto as = adaptive_sampling(ga_source, target.graph, match_diameter, std::move(rows), as_options,
                                  context_.threads, progress, cancel, &solver, weights);
      if (!as) return as.error();
      result.adaptive_sweeps += as->sweeps;
      result.adaptive_moves += as->moves;
      rows = std::move(as->target_rows);
    }
  }
  result.times.adaptive_sampling = since(t);
  if (progress) progress->phase_finished(Phase::kAdaptiveSampling, result.times.adaptive_sampling);
  result.adaptive = true;
  // Per-match d_iso over the final map, from the source sample matrix and the new rows, each
  // shape by its own diameter (the paper's D_iso); the target's distance between two matches is
  // the mean of the two rows' entries, as the source matrix's (SampleSet::from_rows) and
  // adaptive sampling's are (heat-method rows are not exactly symmetric).
  const double half_inv = 0.5 / space_.reported_ga_target().diameter();
  double total = 0;
  for (std::size_t i = 0; i < n; ++i) {
    double sum = 0;
    for (std::size_t l = 0; l < n; ++l) {
      if (l == i) continue;
      sum += std::abs(ga_source.distance(i, l) -
                      (rows.row(i)[rows.source(l)] + rows.row(l)[rows.source(i)]) * half_inv);
    }
    result.matches[i].target_vertex = rows.source(i);
    result.matches[i].d_iso = sum / static_cast<double>(n - 1);
    total += result.matches[i].d_iso;
  }
  result.d_iso = total / static_cast<double>(n);
  return rows;
}

Status Matcher::dense_supported() const {
  if (!swapped_) return Ok{};
  return invalid_argument("dense map: the target is a part of the source, and a dense map from a whole onto its "
                          "part is not supported; match the part onto the whole (swap the two meshes)");
}

void Matcher::to_caller_direction(MatchResult& result) const {
  if (!swapped_) return;
  for (Match& m : result.matches) std::swap(m.source_vertex, m.target_vertex);
  for (auto& [s, t] : result.initial_bijection) std::swap(s, t);
  // Vertices of the whole per sample of the part: not the caller's source order, so dropped.
  for (ScreenedAlternative& a : result.alternatives) a.target_vertices.clear();
  result.ga_target_samples.clear();
  std::swap(result.source_extremities, result.target_extremities);
  std::swap(result.source_shape, result.target_shape);
  result.partial.part = part_side_name(caller_partiality_.part);
  result.partial.source_openness = caller_partiality_.source_openness;
  result.partial.target_openness = caller_partiality_.target_openness;
  result.partial.area_ratio = caller_partiality_.area_ratio;
  result.partial.reason = caller_partiality_.reason + "; matched from the part onto the whole, reported source to target";
}

void Matcher::to_original_ids(MatchResult& result) const {
  if (!space_.coarse()) return;
  for (Match& m : result.matches) {
    m.source_vertex = space_.source_vertex_id(m.source_vertex);
    m.target_vertex = space_.target_vertex_id(m.target_vertex);
  }
  for (auto& [s, t] : result.initial_bijection) {
    s = space_.source_vertex_id(s);
    t = space_.target_vertex_id(t);
  }
  for (ScreenedAlternative& a : result.alternatives) {
    for (std::uint32_t& v : a.target_vertices) v = space_.target_vertex_id(v);
  }
}

std::vector<std::size_t> Matcher::restart_starts(const InitialStage& initial, bool ambiguous) const {
  std::vector<std::size_t> starts{initial.choice.chosen};
  if (options_.restarts <= 1 || !(ambiguous || options_.restart_always)) return starts;
  for (std::size_t k : initial.choice.finalists) {
    if (starts.size() >= options_.restarts) break;
    if (k != initial.choice.chosen) starts.push_back(k);
  }
  while (starts.size() < options_.restarts) starts.push_back(initial.choice.chosen);
  return starts;
}

void Matcher::select_alternative(const InitialStage& initial, MatchResult& result) const {
  const BijectionCandidate& chosen = initial.chosen();
  result.initial_bijection.clear();
  for (const SamplePair& p : chosen.pairs) {
    result.initial_bijection.emplace_back(space_.source().vertex(p.source), space_.target().vertex(p.target));
  }
  result.initial_bijection_d_iso = chosen.d_iso;
  result.chosen_alternative = initial.choice.chosen;
  for (ScreenedAlternative& a : result.alternatives) a.chosen = a.alternative == initial.choice.chosen;
}

Status Matcher::complete(std::vector<std::uint32_t> pi, MatchResult& result, bool keep_rows, GeodesicRows& rows,
                         ProgressSink* progress, const CancelToken* cancel, bool ranking) const {
  const PreparedShape* target = space_.target_shape();
  result.source_shape.diameter = space_.source().diameter();
  result.target_shape.diameter = space_.plain_target().diameter();
  if (!target) return Ok{};
  result.geodesics = geodesic_method_name(options_.geodesics);
  result.source_shape = {space_.source_shape()->report, space_.source_shape()->diameter};
  result.target_shape = {target->report, target->diameter};
  result.distance_scale = distance_scale_name(space_.scale().used);
  result.distance_scale_ratio = space_.scale().ratio;
  if (space_.scale().fell_back) result.warnings.push_back(space_.scale().warning);
  to_original_ids(result);
  // Target rows in match order: row i belongs to the target vertex of match i (what adaptive
  // sampling starts from and the caller may evaluate with; N full rows, so only when read).
  const GeodesicRows& target_rows = space_.ga_target_rows();
  rows = GeodesicRows(target_rows.n_vertices());
  const bool adapt = options_.adaptive && !options_.landmarks_only && !(ranking && options_.restart_sweeps == 0);
  if (adapt || keep_rows) {
    // The rows' copies on all threads (megabytes of fresh pages).
    rows.reserve(pi.size());
    for (std::size_t i = 0; i < pi.size(); ++i) rows.append(target_rows.source(pi[i]));
    parallel_for(pi.size(), context_.threads, [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) {
        const auto from = target_rows.row(pi[i]);
        std::copy(from.begin(), from.end(), rows.mutable_row(i).begin());
      }
    });
  }
  if (adapt) {
    auto adapted = ranking ? adaptive(std::move(rows), result, nullptr, cancel, 1, options_.restart_sweeps)
                           : adaptive(std::move(rows), result, progress, cancel);
    if (!adapted) return adapted.error();
    rows = std::move(*adapted);
  }
  if (space_.partiality().part == PartSide::kSource && rows.n_rows() == pi.size() && !space_.coarse()) {
    result.partial.uncovered_vertices = uncovered_samples(target->samples, rows);
  }
  if (result.orientation_used && !options_.landmarks_only) {
    const PreparedShape& source = *space_.source_shape();
    std::vector<std::uint32_t> target_of(result.matches.size());
    for (std::size_t i = 0; i < target_of.size(); ++i) target_of[i] = result.matches[i].target_vertex;
    result.orientation_score = orientation_consistency(source.mesh, source.normals, source.samples, target->mesh,
                                                       target->normals, target_of);
    if (result.orientation_score < 0.5) {
      result.warnings.push_back("the map reverses orientation (score " + std::to_string(result.orientation_score) +
                                "): it is probably mirrored left to right");
    }
  }
  return Ok{};
}

double Matcher::objective(const MatchResult& result, const GeodesicRows& rows) const {
  const SampleSet& ga_source = space_.ga_source();
  const auto weights = locality_weights(ga_source, context_.locality);
  const std::vector<std::uint32_t>& pi = result.ga_target_samples;
  const PreparedShape* source = space_.source_shape();
  const PreparedShape* target = space_.target_shape();
  if (!source || !target) return weighted_map_d_iso(ga_source, space_.ga_target(), pi, weights);
  const std::vector<float>& source_profiles = source->sample_profiles;
  const std::vector<float>& target_profiles = context_.target_profiles ? *context_.target_profiles : target->sample_profiles;
  if (result.adaptive && rows.n_rows() == ga_source.size()) {
    // The ranking rows are of the GA's distances; the profiles' radii, of the shape's diameter
    // at the matching scale (as the samples' were computed).
    const double profile_diameter = context_.target_profiles ? context_.profile_diameter : target->diameter;
    return weighted_map_d_iso(ga_source, rows, space_.match_diameter(), weights) +
           options_.selection.area_weight *
               disk_profile_mismatch(source_profiles,
                                     disk_area_profiles(target->vertex_areas, rows, profile_diameter, context_.threads));
  }
  const std::size_t radii = std::size(kDiskProfileRadii);
  std::vector<float> mapped;
  mapped.reserve(pi.size() * radii);
  for (std::uint32_t j : pi) {
    const auto first = target_profiles.begin() + static_cast<std::ptrdiff_t>(j * radii);
    mapped.insert(mapped.end(), first, first + static_cast<std::ptrdiff_t>(radii));
  }
  return weighted_map_d_iso(ga_source, space_.ga_target(), pi, weights) +
         options_.selection.area_weight * disk_profile_mismatch(source_profiles, mapped);
}

Result<MatchResult> Matcher::run(ProgressSink* progress, const CancelToken* cancel,
                                 GeodesicRows* final_target_rows) const {
  const auto t0 = Clock::now();
  MatchResult base;
  base.seed = options_.seed;
  base.samples = space_.source().size();
  const Partiality& partiality = space_.partiality();
  base.partial.mode = partial_mode_name(options_.partial);
  base.partial.part = part_side_name(partiality.part);
  base.partial.source_openness = partiality.source_openness;
  base.partial.target_openness = partiality.target_openness;
  base.partial.area_ratio = partiality.area_ratio;
  base.partial.reason = partiality.reason;
  auto initial = initial_bijection(base, progress, cancel);
  if (!initial) return initial.error();
  GeodesicRows rows;
  MatchResult result;
  if (options_.landmarks_only) {
    result = std::move(base);
    auto pi = landmarks(*initial, result);
    if (Status s = complete(std::move(pi), result, final_target_rows != nullptr, rows, progress, cancel); !s) {
      return s.error();
    }
  } else {
    // One run, or restarts from the finalists of phi (MatchOptions::restarts); the lowest
    // objective is kept.
    const auto starts = restart_starts(*initial, base.ambiguous_symmetry);
    std::vector<RestartRun> runs;
    std::vector<MatchResult> after_ga;
    std::vector<std::vector<std::uint32_t>> maps, run_targets;
    GeodesicRows kept_rows;
    double best = std::numeric_limits<double>::infinity(), ga_seconds = 0, as_seconds = 0;
    std::size_t kept = 0;
    for (std::size_t r = 0; r < starts.size(); ++r) {
      InitialStage stage = *initial;
      stage.choice.chosen = starts[r];
      MatchResult attempt = base;
      if (r > 0) select_alternative(stage, attempt);
      const std::uint64_t seed =
          r == 0 ? derive_seed(options_.seed, kGeneticStream) : derive_seed(derive_seed(options_.seed, kRestartStream), r);
      auto ga = genetic_algorithm(stage, attempt, progress, cancel, seed);
      if (!ga) return ga.error();
      ga_seconds += attempt.times.genetic_algorithm;
      if (starts.size() == 1) {
        result = std::move(attempt);
        if (Status s = complete(std::move(*ga), result, final_target_rows != nullptr, rows, progress, cancel); !s) {
          return s.error();
        }
        as_seconds = result.times.adaptive_sampling;
        runs.push_back({starts[r], seed, objective(result, rows), result.d_iso, 1.0});
        break;
      }
      // Ranked on a short run: re-assignment and a few adaptive-sampling sweeps.
      MatchResult probe = attempt;
      GeodesicRows probe_rows;
      if (Status s = complete(*ga, probe, true, probe_rows, progress, cancel, true); !s) return s.error();
      as_seconds += probe.times.adaptive_sampling;
      const double value = objective(probe, probe_rows);
      runs.push_back({starts[r], seed, value, probe.d_iso, 1.0});
      std::vector<std::uint32_t> targets;
      for (const Match& m : probe.matches) targets.push_back(m.target_vertex);
      run_targets.push_back(std::move(targets));
      after_ga.push_back(std::move(attempt));
      maps.push_back(std::move(*ga));
      if (value < best) {
        best = value;
        kept = r;
        kept_rows = std::move(probe_rows);
      }
    }
    if (starts.size() > 1) {
      // Agreement with the kept run's ranking map, by target distance from its rows.
      const double radius = kAgreementRadius * space_.ga_target_diameter();
      for (std::size_t r = 0; r < runs.size() && kept_rows.n_rows() == run_targets[r].size(); ++r) {
        std::size_t agree = 0;
        for (std::size_t i = 0; i < run_targets[r].size(); ++i) agree += kept_rows.row(i)[run_targets[r][i]] <= radius;
        runs[r].agreement = static_cast<double>(agree) / static_cast<double>(std::max<std::size_t>(1, run_targets[r].size()));
      }
      result = std::move(after_ga[kept]);
      if (Status s = complete(std::move(maps[kept]), result, final_target_rows != nullptr, rows, progress, cancel); !s) {
        return s.error();
      }
      as_seconds += result.times.adaptive_sampling;
    }
    result.kept_restart = kept;
    // A single run's objective is its ranking value already (the same result and rows).
    result.objective = starts.size() == 1                      ? runs.front().objective
                       : rows.n_rows() == result.matches.size() ? objective(result, rows)
                                                                : best;
    result.restarts = std::move(runs);
    result.times.genetic_algorithm = ga_seconds;
    result.times.adaptive_sampling = as_seconds;
  }
  if (final_target_rows) *final_target_rows = swapped_ ? GeodesicRows{} : std::move(rows);
  to_caller_direction(result);
  // Indices into the re-sampled whole's samples, not the target's as prepared: not reported.
  if (whole_) result.ga_target_samples.clear();
  result.outlier_factor = options_.outlier_factor;
  result.outliers = mark_outliers(result.matches, options_.outlier_factor);
  assess_confidence(result);
  result.times.total = since(t0) + resample_seconds_;
  return result;
}

}  // namespace isocorr
