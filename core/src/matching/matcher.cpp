#include "isocorr/matching/matcher.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <numeric>
#include <optional>
#include <thread>

#include "isocorr/descriptors/disk_area_profile.h"
#include "isocorr/descriptors/local_rigidity.h"
#include "isocorr/descriptors/surface_fit.h"
#include "isocorr/matching/anchor_hypotheses.h"
#include "isocorr/matching/landmark_placement.h"
#include "isocorr/matching/part_replacement.h"
#include "isocorr/matching/rigid_hypotheses.h"
#include "isocorr/ga/correspondence_problem.h"
#include "isocorr/matching/confidence.h"
#include "isocorr/matching/correspondence.h"
#include "isocorr/matching/orientation_consistency.h"
#include "isocorr/matching/outliers.h"
#include "isocorr/matching/restarts.h"
#include "isocorr/mesh/vertex_clustering.h"
#include "isocorr/refinement/adaptive_sampling.h"
#include "isocorr/refinement/locality_weights.h"
#include "isocorr/util/parallel.h"
#include "isocorr/util/random.h"

namespace isocorr {
namespace {

using Clock = std::chrono::steady_clock;

// Up to this many samples every stage runs as it was tuned (N = 100, the default: results stay
// as they were); beyond, the shortcuts below, each measured in docs/algorithm.md (*Growth with
// N*):
// - the polish of the GA's elite (refine_assignment) lets each sample take only the nearest
//   kPolishTargetsPerMatch targets of its image: a round's costs O(N^2 K), not O(N^3);
// - the re-assignment onto candidates lets each match take its nearest
//   kReassignCandidatesPerMatch of the ~3 N candidates (CandidateRefinementOptions' own
//   default, 400, takes all of them up to N = 100).
constexpr std::size_t kTunedSamples = 100;
constexpr std::size_t kPolishTargetsPerMatch = 128;
constexpr std::size_t kReassignCandidatesPerMatch = 128;

// The first vertex not `taken` in breadth-first order from `from` (neighbours in adjacency order),
// or `from` itself when its component has none. O(V + E) at worst.
std::uint32_t nearest_free_vertex(const EdgeGraph& graph, std::uint32_t from, const std::vector<std::uint8_t>& taken) {
  std::vector<std::uint8_t> seen(graph.n_vertices(), 0);
  std::vector<std::uint32_t> queue{from};
  seen[from] = 1;
  for (std::size_t q = 0; q < queue.size(); ++q) {
    for (const auto& nb : graph.neighbors(queue[q])) {
      if (seen[nb.vertex]) continue;
      if (!taken[nb.vertex]) return nb.vertex;
      seen[nb.vertex] = 1;
      queue.push_back(nb.vertex);
    }
  }
  return from;
}

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

Error stop_error(const CancelToken& cancel, const char* where) {
  return Error{cancel.cancelled() ? ErrorCode::kCancelled : ErrorCode::kDeadlineExceeded, where};
}

// The default ShapePreparer: the one rule (prepare_for_match) on a copy of the shape's mesh.
Result<std::shared_ptr<const PreparedShape>> prepare_again(const PreparedShape& shape, const MatchOptions& options,
                                                           const CancelToken* cancel) {
  auto prepared = prepare_for_match(shape.full_mesh(), options, cancel);
  if (!prepared) return prepared.error();
  return std::make_shared<const PreparedShape>(std::move(*prepared));
}

}  // namespace

Matcher::Matcher(MatchSpace space, MatchOptions options) : space_(std::move(space)), options_(std::move(options)) {
  context_.threads = options_.threads;
  context_.tau = options_.tau;
  context_.locality = options_.locality;
  context_.target_scale = space_.scale().ratio;
  context_.target_profiles = space_.target_profiles();
  context_.profile_diameter = space_.profile_diameter();
  // The GA runs over the N source samples; a larger whole adds dummy genes, not chromosomes.
  ga_ = options_.ga;
  ga_.max_generations = ga_generations(options_);
  ga_.population = population_size(options_.ga, space_.source().size());
  candidates_.max_rounds = options_.candidate_rounds;
  if (space_.ga_source().size() > kTunedSamples) candidates_.max_candidates_per_match = kReassignCandidatesPerMatch;
  adaptive_sigmas_ = options_.adaptive_stages;
  adaptive_sigmas_.push_back(options_.locality);
}

MatchContext Matcher::run_context(ProgressSink* progress, const CancelToken* cancel) const {
  MatchContext run = context_;
  run.progress = progress;
  run.cancel = cancel;
  return run;
}

struct Matcher::SharedRigidMotions {
  std::once_flag once;
  RigidMotions motions;
};

Result<Matcher> Matcher::create(const PreparedShape& source, const PreparedShape& target, MatchOptions options,
                                const MatcherSetup& setup) {
  if (Status s = validate_options(options); !s) return s.error();
  if (!options.landmarks_only) return create_part_runs(source, target, std::move(options), setup, false);
  auto matcher = create_one(source, target, options, setup, false, nullptr, false);
  if (!matcher) return matcher.error();
  if (matcher->caller_partiality_.part != PartSide::kNone) {
    // phi alone is wrong on most parts (docs/algorithm.md, Landmarks): the full match runs, as
    // a full match would, on the shapes prepared as it prepares them (landmarks have edge-path
    // distances only, unless those were asked for, and large meshes a coarse copy).
    MatchOptions full = options;
    full.landmarks_only = false;
    full.adaptive = true;  // landmarks leave it off; the full match has it
    full.restarts = std::min(full.restarts, kPartLandmarkRestarts);
    full.adaptive_cycles = std::min(full.adaptive_cycles, kPartLandmarkCycles);
    std::array<std::shared_ptr<const PreparedShape>, 2> shapes;
    const auto t = Clock::now();
    if (preparation_method(full) != preparation_method(options) || matcher->space_.coarse()) {
      const PreparedShape* given[2] = {&source, &target};
      for (int k = 0; k < 2; ++k) {
        auto prepared = setup.prepare ? setup.prepare(*given[k], full, setup.cancel)
                                      : prepare_again(*given[k], full, setup.cancel);
        if (!prepared) return prepared.error();
        shapes[k] = std::move(*prepared);
      }
    }
    const double seconds = since(t);
    auto whole_match = shapes[0] ? create(*shapes[0], *shapes[1], std::move(full), setup)
                                 : create(source, target, std::move(full), setup);
    if (!whole_match) return whole_match.error();
    whole_match->landmarks_of_full_ = true;
    whole_match->own_shapes_ = std::move(shapes);
    whole_match->resample_seconds_ += seconds;
    return whole_match;
  }
  return matcher;
}

Result<Matcher> Matcher::create_part_runs(const PreparedShape& source, const PreparedShape& target,
                                          MatchOptions options, const MatcherSetup& setup, bool rigid) {
  auto matcher = create_one(source, target, options, setup, false, nullptr, rigid);
  if (!matcher) return matcher.error();
  if (matcher->space_.partiality().part == PartSide::kSource && !options.landmarks_only &&
      !matcher->space_.ga_source_bounds().exact()) {
    // A part: the whole sampled at the part's spacing whatever the area ratio, with phi's
    // alternatives anchored inside the part too; run beside the first, the one whose final map
    // fits the part's distance bounds better is kept (run()).
    // The same whole at the same spacing is prepared once (a small part's first run has it).
    // The rigid twin's runs are on the same whole: the second run's whole is kept for its second
    // run (variant_whole_; the twin's first run has its own matcher's whole, or none).
    MatcherSetup reuse = setup;
    if (!rigid) matcher->variant_whole_ = std::make_shared<KeptWhole>();
    reuse.prepare = [given = setup.prepare, first = matcher->whole_, kept = matcher->variant_whole_](
                        const PreparedShape& shape, const MatchOptions& with,
                        const CancelToken* cancel) -> Result<std::shared_ptr<const PreparedShape>> {
      if (first && first->samples.size() == with.samples) return first;
      if (kept) {
        const std::lock_guard<std::mutex> lock(kept->mutex);
        if (kept->whole && kept->whole->samples.size() == with.samples) return kept->whole;
      }
      auto prepared = given ? given(shape, with, cancel) : prepare_again(shape, with, cancel);
      if (prepared && kept) {
        const std::lock_guard<std::mutex> lock(kept->mutex);
        kept->whole = *prepared;
      }
      return prepared;
    };
    if (rigid) matcher->rigid_motions_ = std::make_shared<SharedRigidMotions>();
    // The twin's second run differs from its first only by the whole's sampling (the anchored
    // hypotheses are replaced by the rigid ones): where the first run has the whole at the part's
    // spacing already (a small part), the second would be the same computation, so it is not run.
    const Partiality& part = matcher->space_.partiality();
    const std::size_t n = matcher->space_.source().size();
    if (rigid && whole_samples_for(part, n) == whole_samples_at_part_spacing(part, n)) return matcher;
    matcher->make_variant_ = [&source, &target, options, reuse, bounds = matcher->space_.part_bounds(), rigid,
                              motions = matcher->rigid_motions_] {
      auto made = create_one(source, target, options, reuse, true, bounds, rigid);
      if (made) made->rigid_motions_ = motions;
      return made;
    };
    if (!rigid) {
      // The same two runs again from phi's rigid hypotheses alone (rigid_hypotheses.h); run()
      // keeps the result whose map is the more nearly rigid (local_rigidity.h).
      // Its wholes are the same as this matcher's: the one prepared here is handed on, and the
      // second run's (variant_whole_) once that run has prepared it.
      matcher->make_rigid_twin_ = [&source, &target, options, reuse] {
        return create_part_runs(source, target, options, reuse, true);
      };
    }
  }
  return matcher;
}

Result<Matcher> Matcher::create_one(const PreparedShape& source, const PreparedShape& target, MatchOptions options,
                                    const MatcherSetup& setup, bool variant,
                                    std::shared_ptr<const PartBounds> part_bounds, bool rigid) {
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
  const std::size_t m = variant ? whole_samples_at_part_spacing(space->partiality(), n)
                                : whole_samples_for(space->partiality(), n);
  if (!variant && setup.max_bytes > 0 && space->partiality().part == PartSide::kSource && space->target_shape()) {
    // The part is known now, before its whole is prepared again: its match's own estimate.
    const std::size_t part_vertices = space->source_shape()->full_mesh().n_vertices();
    const std::size_t whole_vertices = space->target_shape()->full_mesh().n_vertices();
    const std::size_t second = whole_samples_at_part_spacing(space->partiality(), n);
    const std::size_t bytes = estimate_part_match_bytes(part_vertices, whole_vertices, second, options);
    if (bytes > setup.max_bytes) {
      return Error{ErrorCode::kResourceExhausted,
                   std::string(options.landmarks_only ? "the landmarks of a part come from a full match, which"
                                                      : "the part's match") +
                       " would need about " + std::to_string(bytes >> 20) + " MiB (a part of " +
                       std::to_string(part_vertices) + " vertices onto a whole of " + std::to_string(whole_vertices) +
                       ", " + std::to_string(n) + " samples, the whole sampled again with " + std::to_string(second) +
                       "), above the per-job limit of " + std::to_string(setup.max_bytes >> 20) +
                       " MiB; use fewer samples or smaller meshes"};
    }
  }
  if (m > n && !options.landmarks_only && space->target_shape()) {
    const auto t = Clock::now();
    MatchOptions resampling = options;
    resampling.samples = m;
    auto prepared = setup.prepare ? setup.prepare(*space->target_shape(), resampling, setup.cancel)
                                  : prepare_again(*space->target_shape(), resampling, setup.cancel);
    if (!prepared) return prepared.error();
    whole = std::move(*prepared);
    seconds = since(t);
    auto resampled = MatchSpace::of_shapes(*space->source_shape(), *whole, options);
    if (!resampled) return resampled.error();
    space = std::move(resampled);
  }
  space->bound_part(std::move(part_bounds));
  Matcher matcher(std::move(*space), std::move(options));
  matcher.swapped_ = swap;
  matcher.caller_partiality_ = as_asked;
  matcher.whole_ = std::move(whole);
  matcher.resample_seconds_ = seconds;
  matcher.anchors_ = variant && !rigid;
  matcher.rigid_phi_ = rigid;
  const MatchSpace& made = matcher.space_;
  const MatchOptions& o = matcher.options_;
  if (o.coarse_target && o.adaptive && !o.landmarks_only && made.source_shape() && made.target_shape()) {
    // A target much denser than the source: its re-assignment and adaptive sampling on a copy
    // at the source's density (coarse_target.h), made once here, its time in the result's total.
    const PreparedShape& s = *made.source_shape();
    const PreparedShape& t = *made.target_shape();
    const auto area = [](const PreparedShape& shape) {
      return std::accumulate(shape.vertex_areas.begin(), shape.vertex_areas.end(), 0.0);
    };
    const std::size_t k = coarse_target_vertices(s.mesh.n_vertices(), area(s), t.mesh.n_vertices(), area(t),
                                                 made.ga_source().size());
    if (k > 0) {
      const auto tc = Clock::now();
      auto copy = make_coarse_target(t.mesh, k);
      if (!copy) return copy.error();
      calibrate_coarse_target(*copy, made.ga_target_rows(), matcher.context_.threads);
      matcher.coarse_target_ = std::make_shared<const CoarseTarget>(std::move(*copy));
      matcher.resample_seconds_ += since(tc);
    }
  }
  return matcher;
}

Result<Matcher> Matcher::create(const SampleSet& source, const SampleSet& target, MatchOptions options) {
  if (Status s = validate_options(options); !s) return s.error();
  if (options.adaptive) return invalid_argument("adaptive sampling needs meshes, not only distance matrices");
  auto space = MatchSpace::of_sample_sets(source, target);
  if (!space) return space.error();
  return Matcher(std::move(*space), std::move(options));
}

Result<InitialStage> Matcher::initial_bijection(MatchResult& result, const MatchContext& run) const {
  const SampleSet& source = space_.source();
  const SampleSet& target = space_.target();
  ProgressSink* progress = run.progress;
  const CancelToken* cancel = run.cancel;
  if (progress) progress->phase_started(Phase::kInitialBijection);
  const auto t = Clock::now();
  auto phi = find_initial_bijection(source, target, options_.initial,
                                    derive_seed(options_.seed, kInitialBijectionStream), progress, cancel);
  if (!phi) return phi.error();
  InitialStage stage{std::move(*phi), {}};
  if (anchors_ && !space_.source_bounds().exact()) {
    // A part: hypotheses anchored deep inside it join the extremities' alternatives.
    for (BijectionCandidate& c : anchor_hypotheses(source, space_.source_bounds(), target, context_.tau,
                                                          kAnchorHypotheses, run.threads)) {
      stage.phi.alternatives.push_back(std::move(c));
    }
  }
  if (rigid_phi_ && !space_.source_bounds().exact() && space_.source_shape() && space_.target_shape() &&
      !space_.coarse()) {
    // The rigid twin: phi's alternatives are the part's rigid alignments onto the whole.
    const PreparedShape& part = *space_.source_shape();
    const PreparedShape& whole = *space_.target_shape();
    std::vector<Vec3> points, normals, whole_points;
    for (std::uint32_t v : source.vertices()) {
      points.push_back(part.mesh.positions[v]);
      normals.push_back(part.normals.normals[v]);
    }
    for (std::uint32_t v : target.vertices()) whole_points.push_back(whole.mesh.positions[v]);
    const RigidHypothesesInput input{source, points, normals, whole_points, whole.mesh.positions, whole.normals.normals};
    const std::uint64_t seed = derive_seed(options_.seed, kRigidHypothesesStream);
    std::vector<BijectionCandidate> rigid;
    if (rigid_motions_) {
      // Both of the twin's runs have the same part samples and the same whole's surface: one
      // search, by the run that gets here first (the other waits for it).
      std::call_once(rigid_motions_->once, [&] { rigid_motions_->motions = search_rigid_motions(input, seed, run.threads); });
      rigid = rigid_hypotheses(input, rigid_motions_->motions, kRigidHypotheses);
    } else {
      rigid = rigid_hypotheses(input, seed, kRigidHypotheses, run.threads);
    }
    if (!rigid.empty()) stage.phi.alternatives = std::move(rigid);
  }
  stage.choice = choose_bijection({.source = source,
                                   .target = target,
                                   .candidates = stage.phi.alternatives,
                                   .source_shape = space_.source_shape(),
                                   .target_shape = space_.target_shape()},
                                  options_.selection, options_.adaptive_sampling, run);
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
  std::vector<std::uint32_t> sources(k);
  for (std::size_t i = 0; i < k; ++i) sources[i] = chosen.pairs[i].source;
  // Each checked against its neighbours' images (landmark_placement.h).
  const std::vector<std::uint32_t> images = place_landmarks(source, target, sources, map);
  for (std::size_t i = 0; i < k; ++i) marks[i] = {sources[i], images.empty() ? map[sources[i]] : images[i]};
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
                                                              std::uint64_t seed, const MatchContext& run_context) const {
  ProgressSink* progress = run_context.progress;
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
  auto run = run_genetic_algorithm(problem, ga_, seed, run_context.threads, Phase::kGeneticAlgorithm, progress,
                                   run_context.cancel);
  if (!run) return run.error();
  result.generations = run->generations;
  result.ga_stop = ga_stop_name(run->stop);
  result.ga_fitness = run->best_fitness;
  std::vector<std::uint32_t> pi(run->best.begin(), run->best.begin() + static_cast<std::ptrdiff_t>(problem.matches()));
  result.paper_ga_d_iso = weighted_map_d_iso(ga_source, space_.reported_ga_target(), pi, {});
  // The GA's fitness sees distances to phi only; a few assignment rounds against the whole
  // map (Eq. 2 with phi' = all matches) polish its elite (docs/algorithm.md).
  if (options_.refinement_rounds > 0) {
    const auto weights = locality_weights(ga_source, context_.locality);
    const AssignmentRefinementOptions polish{
        .max_targets_per_match = pi.size() > kTunedSamples ? kPolishTargetsPerMatch : 0,
        .threads = run_context.threads};
    auto refined =
        refine_assignment(ga_source, ga_target, pi, orientation_cost, options_.refinement_rounds, weights, polish);
    if (!weights.empty() || problem.map_d_iso(refined) < problem.map_d_iso(pi)) pi = std::move(refined);
  }
  // The polish is part of the GA's phase (O(rounds N^3) up to kTunedSamples, O(rounds N^2 K) beyond).
  result.times.genetic_algorithm = since(t);
  if (progress) progress->phase_finished(Phase::kGeneticAlgorithm, result.times.genetic_algorithm);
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

Result<GeodesicRows> Matcher::adaptive(GeodesicRows rows, MatchResult& result, std::uint32_t cycles,
                                       std::uint32_t max_sweeps, const MatchContext& run) const {
  ProgressSink* progress = run.progress;
  if (!space_.target_shape()) return invalid_argument("adaptive sampling needs meshes, not only distance matrices");
  const PreparedShape& target = *space_.target_shape();
  const SampleSet& ga_source = space_.ga_source();
  const double match_diameter = space_.match_diameter();
  if (progress) progress->phase_started(Phase::kAdaptiveSampling);
  const auto t = Clock::now();
  const std::uint32_t sweep_cap = max_sweeps > 0 ? std::min(options_.adaptive_sampling.max_sweeps, max_sweeps) : 0;
  const std::size_t n = rows.n_rows();
  // The GA's map lives on the N target samples: re-assign it at once onto about
  // candidate_factor x N evenly spread vertices (candidate_refinement.h), then run adaptive
  // sampling (its stages, then the final run); `adaptive_cycles` times.
  // A dense target (coarse_target_): both stages on its copy (`rows` are the copy's,
  // rows_on_copy), its distances at the scale of the GA's (copy->scale).
  const CoarseTarget* copy = coarse_target_.get();
  const TriangleMesh& stage_mesh = copy ? copy->mesh : target.mesh;
  const EdgeGraph& stage_graph = copy ? copy->graph : target.graph;
  const double stage_diameter = copy ? match_diameter * copy->scale : match_diameter;
  result.coarse_target_vertices = copy ? copy->mesh.n_vertices() : 0;
  std::vector<std::uint32_t> candidates;
  if (options_.candidate_factor > 0) {
    auto clusters = cluster_vertices(stage_mesh, std::size_t{options_.candidate_factor} * n);
    if (!clusters) return clusters.error();
    candidates = std::move(clusters->original_vertex);
  }
  const auto local_weights = locality_weights(ga_source, context_.locality);
  // Re-assignment and adaptive sampling come back to vertices they left (a fifth to a quarter
  // of their rows on the benchmark pairs): rows kept by vertex, up to N of them (one row set
  // more).
  const DistanceSolver solver = (copy ? DistanceSolver{} : space_.target_solver()).cached(n);
  if (copy && rows.n_vertices() != copy->mesh.n_vertices()) return invalid_argument("adaptive: rows not on the copy");
  for (std::uint32_t cycle = 0; cycle < cycles; ++cycle) {
    if (options_.candidate_factor > 0) {
      auto refined = refine_on_candidates({.source = ga_source,
                                           .target_graph = stage_graph,
                                           .target_diameter = stage_diameter,
                                           .candidates = candidates,
                                           .solver = &solver,
                                           .weights = local_weights},
                                          rows, candidates_, run);
      if (!refined) return refined.error();
      result.candidate_rounds += refined->rounds;
      result.candidate_moves += refined->moves;
    }
    for (const double sigma : adaptive_sigmas_) {
      const auto weights = sigma == context_.locality ? local_weights : locality_weights(ga_source, sigma);
      auto as = adaptive_sampling({.source = ga_source,
                                   .target_graph = stage_graph,
                                   .target_diameter = stage_diameter,
                                   .target_rows = std::move(rows),
                                   .solver = &solver,
                                   .weights = weights},
                                  options_.adaptive_sampling, run,
                                  {.first_sweep = result.adaptive_sweeps, .max_sweeps = sweep_cap});
      if (!as) return as.error();
      result.adaptive_sweeps += as->sweeps;
      result.adaptive_moves += as->moves;
      rows = std::move(as->target_rows);
    }
  }
  if (copy) {
    // Back onto the target: each match at its copy vertex's own target vertex, with the
    // target's own rows there (the GA's distances), from which everything below is computed. A
    // local search among the group's members gained nothing on the 200K scan (docs/algorithm.md,
    // *Speed*): by linearised copy distances it cannot see inside a group, by the target's own
    // rows it costs N rows more.
    std::vector<std::uint32_t> lifted(n);
    for (std::size_t i = 0; i < n; ++i) lifted[i] = copy->original_vertex[rows.source(i)];
    rows = GeodesicRows(target.graph.n_vertices());
    rows.compute(target.graph, space_.target_solver(), lifted, run.threads);
  }
  result.times.adaptive_sampling = since(t);
  if (progress) progress->phase_finished(Phase::kAdaptiveSampling, result.times.adaptive_sampling);
  result.adaptive = true;
  set_final_map(rows, result);
  return rows;
}

void Matcher::set_final_map(const GeodesicRows& rows, MatchResult& result) const {
  // Per-match d_iso over the final map, from the source sample matrix and the rows, each shape
  // by its own diameter (the paper's D_iso); the target's distance between two matches is the
  // mean of the two rows' entries, as the source matrix's (SampleSet::from_rows) and adaptive
  // sampling's are (heat-method rows are not exactly symmetric).
  const SampleSet& ga_source = space_.ga_source();
  const std::size_t n = rows.n_rows();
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
}

GeodesicRows Matcher::rows_on_copy(const std::vector<std::uint32_t>& target_vertices, unsigned threads) const {
  const CoarseTarget& copy = *coarse_target_;
  const std::size_t n = target_vertices.size();
  // The GA's targets are samples, a sample spacing apart, so their groups are distinct; should
  // two share one, the later match takes the nearest free copy vertex by breadth-first search.
  std::vector<std::uint32_t> at(n);
  std::vector<std::uint8_t> taken(copy.mesh.n_vertices(), 0);
  for (std::size_t i = 0; i < n; ++i) {
    std::uint32_t c = copy.copy_vertex[target_vertices[i]];
    if (taken[c]) c = nearest_free_vertex(copy.graph, c, taken);
    taken[c] = 1;
    at[i] = c;
  }
  // Rows the calibration computed are copied; the rest computed together.
  const std::vector<std::uint32_t>& known = copy.sample_rows.sources();
  GeodesicRows rows(copy.mesh.n_vertices());
  rows.reserve(n);
  std::vector<std::size_t> missing;
  std::vector<std::uint32_t> missing_at;
  for (std::size_t i = 0; i < n; ++i) {
    const auto k = std::find(known.begin(), known.end(), at[i]);
    if (k != known.end()) {
      rows.append(at[i], copy.sample_rows.row(static_cast<std::size_t>(k - known.begin())));
    } else {
      rows.append(at[i]);
      missing.push_back(i);
      missing_at.push_back(at[i]);
    }
  }
  if (!missing.empty()) rows.recompute(missing, copy.graph, DistanceSolver{}, missing_at, threads);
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

Result<GeodesicRows> Matcher::complete(std::vector<std::uint32_t> pi, MatchResult& result, Completion how,
                                       const MatchContext& run) const {
  const PreparedShape* target = space_.target_shape();
  result.source_shape.diameter = space_.source().diameter();
  result.target_shape.diameter = space_.plain_target().diameter();
  if (!target) return GeodesicRows{};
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
  GeodesicRows rows(target_rows.n_vertices());
  const bool adapt = options_.adaptive && !options_.landmarks_only && !(how.ranking && options_.restart_sweeps == 0);
  if (adapt && coarse_target_) {
    // The stages run on the copy: their rows are the copy's (the target's are computed after).
    std::vector<std::uint32_t> at(pi.size());
    for (std::size_t i = 0; i < pi.size(); ++i) at[i] = target_rows.source(pi[i]);
    rows = rows_on_copy(at, run.threads);
  } else if (adapt || how.keep_rows) {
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
    auto adapted = how.ranking ? adaptive(std::move(rows), result, 1, options_.restart_sweeps, run_context(nullptr, run.cancel))
                               : adaptive(std::move(rows), result, options_.adaptive_cycles, 0, run);
    if (!adapted) return adapted.error();
    rows = std::move(*adapted);
  }
  if (space_.partiality().part == PartSide::kSource && rows.n_rows() == pi.size() && !space_.coarse()) {
    result.partial.uncovered_vertices = uncovered_samples(target->samples, rows);
    result.partial.uncovered_share = static_cast<double>(result.partial.uncovered_vertices.size()) /
                                     static_cast<double>(std::max<std::size_t>(1, target->samples.size()));
    const DistanceBounds& bounds = space_.source_bounds();
    if (!bounds.exact() && bounds.margins().size() == rows.n_rows()) {
      // Interior: over one sample spacing from the part's boundary (the part's surface then
      // surrounds the sample, so a right map surrounds its image with other images).
      const double spacing = space_.source().median_spacing();
      std::vector<std::uint8_t> interior(rows.n_rows());
      for (std::size_t i = 0; i < interior.size(); ++i) interior[i] = bounds.margins()[i] > spacing ? 1 : 0;
      const InteriorGaps gaps = interior_gaps(rows, interior);
      result.partial.interior_matches = gaps.interior;
      result.partial.gap_matches = gaps.beside_gaps;
    }
  }
  if (result.orientation_used && !options_.landmarks_only) {
    const PreparedShape& source = *space_.source_shape();
    std::vector<std::uint32_t> target_of(result.matches.size());
    for (std::size_t i = 0; i < target_of.size(); ++i) target_of[i] = result.matches[i].target_vertex;
    result.orientation_score = orientation_consistency(source.mesh, source.normals, source.samples, target->mesh,
                                                       target->normals, target_of);
    if (result.orientation_score < kReversedBelow) {
      result.warnings.push_back("the map reverses orientation (score " + std::to_string(result.orientation_score) +
                                "): it is probably mirrored left to right");
    }
  }
  return rows;
}

void Matcher::replace_part_map(GeodesicRows& rows, MatchResult& result) const {
  const PreparedShape* target = space_.target_shape();
  if (!target || !result.adaptive || options_.landmarks_only || space_.partiality().part != PartSide::kSource ||
      space_.coarse() || rows.n_rows() != result.matches.size()) {
    return;
  }
  const PartReplacement moved = replace_by_bounds(space_.ga_source(), space_.ga_source_bounds(), space_.match_diameter(),
                                                  target->graph, space_.target_solver(), rows, context_.threads);
  result.partial.replaced_matches = static_cast<std::uint32_t>(moved.moves);
  if (moved.moves > 0) set_final_map(rows, result);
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

Result<MatchResult> Matcher::run_in_space(const MatchContext& run, GeodesicRows& rows, bool keep_rows) const {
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
  auto initial = initial_bijection(base, run);
  if (!initial) return initial.error();
  if (options_.landmarks_only) {
    MatchResult result = std::move(base);
    auto pi = landmarks(*initial, result);
    auto completed = complete(std::move(pi), result, {.keep_rows = keep_rows}, run);
    if (!completed) return completed.error();
    rows = std::move(*completed);
    return result;
  }
  if (rigid_phi_ && initial->phi.alternatives.size() > 1) return run_rigid_hypotheses(*initial, base, rows, keep_rows, run);
  return run_from_starts(*initial, base, rows, keep_rows, run);
}

void Matcher::keep_landmarks(MatchResult& result) const {
  std::vector<Match> marks;
  for (const std::uint32_t e : extremity_indices(space_.source(), options_.initial)) {
    for (const Match& m : result.matches) {
      if (m.sample == e) marks.push_back(m);
    }
  }
  result.matches = std::move(marks);
}

double Matcher::map_rigidity(const MatchResult& result) const {
  const PreparedShape* source = space_.source_shape();
  const PreparedShape* target = space_.target_shape();
  const SampleSet& samples = space_.source();
  const std::size_t n = result.matches.size();
  if (!source || !target || options_.landmarks_only) return std::numeric_limits<double>::quiet_NaN();
  const auto& from = source->full_mesh().positions;
  const auto& to = target->full_mesh().positions;
  std::vector<Vec3> p(n), q(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Match& a = result.matches[i];
    if (a.sample >= samples.size() || a.source_vertex >= from.size() || a.target_vertex >= to.size()) {
      return std::numeric_limits<double>::quiet_NaN();
    }
    p[i] = from[a.source_vertex];
    q[i] = to[a.target_vertex];
  }
  return local_rigidity(p, q, [&](std::size_t i, std::size_t j) {
    return samples.distance(result.matches[i].sample, result.matches[j].sample);
  });
}

double Matcher::map_surface_fit(const MatchResult& result) const {
  const PreparedShape* source = space_.source_shape();
  const PreparedShape* target = space_.target_shape();
  const SampleSet& samples = space_.source();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // Only a part's confidence uses it (confidence_model.h); a complete pair does not pay for it.
  if (!source || !target || options_.landmarks_only || source->given_mesh || target->given_mesh ||
      space_.partiality().part == PartSide::kNone) {
    return nan;
  }
  const std::size_t n = result.matches.size();
  std::vector<std::uint32_t> from(n), to(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (result.matches[i].sample >= samples.size()) return nan;
    from[i] = result.matches[i].source_vertex;
    to[i] = result.matches[i].target_vertex;
  }
  double area = 0;
  for (double a : source->vertex_areas) area += a;
  const SurfaceFitInput input{.source_positions = source->mesh.positions,
                              .target_positions = target->mesh.positions,
                              .target_normals = target->normals.normals,
                              .source_vertices = from,
                              .target_vertices = to,
                              .source_distance =
                                  [&](std::size_t i, std::size_t j) {
                                    return samples.distance(result.matches[i].sample, result.matches[j].sample);
                                  },
                              .spacing = n > 0 ? std::sqrt(area / static_cast<double>(n)) : 0.0};
  return surface_fit(input, context_.threads);
}

double Matcher::surface_fit_of(MatchResult& result) const {
  if (std::isnan(result.surface_fit)) result.surface_fit = map_surface_fit(result);
  return result.surface_fit;
}

double Matcher::part_distortion(const GeodesicRows& rows) const {
  const SampleSet& part = space_.ga_source();
  const std::size_t n = part.size();
  if (rows.n_rows() != n || n < 2) return std::numeric_limits<double>::infinity();
  const DistanceBounds& bounds = space_.ga_source_bounds();
  const double inv = 1.0 / space_.match_diameter();
  double total = 0;
  for (std::uint32_t i = 0; i < n; ++i) {
    for (std::uint32_t l = 0; l < n; ++l) {
      if (l != i) total += bounds.residual(part.distance(i, l), i, l, rows.row(i)[rows.source(l)] * inv);
    }
  }
  return total / static_cast<double>(n * (n - 1));
}

// What finish() needs of a run: its result and final rows, and the part's second matcher
// when its map was kept (it holds the space the rows are in).
struct Matcher::RunPair {
  MatchResult result;
  GeodesicRows rows;
  std::optional<Matcher> variant;
  bool variant_kept = false;
  Clock::time_point t0;
};

Result<MatchResult> Matcher::run(ProgressSink* progress, const CancelToken* cancel,
                                 GeodesicRows* final_target_rows) const {
  if (!make_rigid_twin_) return run_once(progress, cancel, final_target_rows);
  const auto t0 = Clock::now();
  // The whole kept for the twin is let go however run() ends.
  struct LetGo {
    KeptWhole* kept;
    ~LetGo() {
      if (!kept) return;
      const std::lock_guard<std::mutex> lock(kept->mutex);
      kept->whole.reset();
    }
  } let_go{variant_whole_.get()};
  auto first = run_pair(progress, cancel, true);
  if (!first) return first.error();
  // While the twin runs, the first run's second matcher is needed only if its map was kept.
  if (!first->variant_kept) first->variant.reset();
  const double first_fit = (first->variant_kept ? &*first->variant : this)->surface_fit_of(first->result);
  auto twin = make_rigid_twin_();
  if (!twin) return twin.error();
  twin->landmarks_of_full_ = landmarks_of_full_;
  auto other = twin->run_pair(nullptr, cancel, true);
  if (!other) return other.error();
  // Two measures must agree before the twin's map replaces the first: it fits the whole's
  // surface better (surface_fit.h; the twin's runs chose by it) and it is more nearly rigid
  // (local_rigidity.h); where a value is unknown the first stays. Either measure alone breaks
  // right maps that the other keeps (docs/algorithm.md, Partial shapes). Only the kept one is
  // finished (its matches placed again by the part's bounds, finish()): the comparison is of the
  // maps as the runs left them.
  const double first_rigidity = first->result.local_rigidity, twin_rigidity = other->result.local_rigidity;
  const double twin_fit = (other->variant_kept ? &*other->variant : &*twin)->surface_fit_of(other->result);
  const bool take_twin = twin_fit < first_fit && twin_rigidity < first_rigidity;
  MatchResult result = take_twin ? twin->finish(std::move(*other), final_target_rows)
                                 : finish(std::move(*first), final_target_rows);
  result.partial.rigid_twin = take_twin ? "twin kept" : "first kept";
  result.partial.other_rigidity = take_twin ? first_rigidity : twin_rigidity;
  result.times.total = since(t0) + resample_seconds_;
  return result;
}

Result<MatchResult> Matcher::run_once(ProgressSink* progress, const CancelToken* cancel,
                                      GeodesicRows* final_target_rows) const {
  auto pair = run_pair(progress, cancel, final_target_rows != nullptr);
  if (!pair) return pair.error();
  return finish(std::move(*pair), final_target_rows);
}

Result<Matcher::RunPair> Matcher::run_pair(ProgressSink* progress, const CancelToken* cancel, bool want_rows) const {
  RunPair out;
  out.t0 = Clock::now();
  GeodesicRows& rows = out.rows;
  GeodesicRows other_rows;
  // A part's two runs are independent (each its own space, seeds and rows): the variant runs on
  // a thread of its own beside this one unless one thread was asked for. Progress is reported
  // by this run only, from the calling thread.
  std::optional<Result<MatchResult>> other;
  std::optional<Matcher>& variant = out.variant;
  std::exception_ptr variant_failure;
  std::thread beside;
  const bool two_runs = static_cast<bool>(make_variant_);
  const auto run_variant = [&] {
    try {
      auto made = make_variant_();
      if (!made) {
        other.emplace(made.error());
        return;
      }
      variant.emplace(std::move(*made));
      other.emplace(variant->run_in_space(variant->run_context(nullptr, cancel), other_rows, true));
    } catch (...) {
      variant_failure = std::current_exception();
    }
  };
  const bool side_by_side = two_runs && (context_.threads == 0 ? default_thread_count() : context_.threads) > 1;
  if (side_by_side) beside = std::thread(run_variant);
  auto ran = [&] {
    try {
      return run_in_space(run_context(progress, cancel), rows, want_rows || two_runs);
    } catch (...) {
      if (beside.joinable()) beside.join();
      throw;
    }
  }();
  if (beside.joinable()) beside.join();
  if (variant_failure) std::rethrow_exception(variant_failure);
  if (!ran) return ran.error();
  MatchResult& result = out.result;
  result = std::move(*ran);
  if (two_runs) {
    if (!side_by_side) run_variant();
    if (variant_failure) std::rethrow_exception(variant_failure);
    Result<MatchResult>& second = *other;
    if (!second) return second.error();
    // Two measures must agree before the variant replaces the first run: the part's distance
    // bounds (part_distortion) and the objective restarts are ranked by (locality-weighted
    // distortion plus the disk-area term, which tells symmetric maps apart). The rigid twin's
    // two runs, which chose their maps by the surface fit, are compared by it too.
    const bool take_variant =
        rigid_phi_ ? variant->surface_fit_of(*second) < surface_fit_of(result)
                   : variant->part_distortion(other_rows) < part_distortion(rows) && second->objective < result.objective;
    // How far the two runs agree (a confidence signal): the variant's targets against this
    // run's final rows, both over the part's samples in the same order and on the same whole.
    double agreement = std::numeric_limits<double>::quiet_NaN();
    if (rows.n_rows() == result.matches.size() && second->matches.size() == result.matches.size()) {
      std::vector<std::uint32_t> targets(second->matches.size());
      for (std::size_t i = 0; i < targets.size(); ++i) targets[i] = second->matches[i].target_vertex;
      agreement = restart_agreement(rows, targets, kAgreementRadius * space_.ga_target_diameter());
    }
    result.partial.runs_agreement = second->partial.runs_agreement = agreement;
    if (take_variant) {
      result = std::move(*second);
      rows = std::move(other_rows);
      out.variant_kept = true;
    }
  }
  const Matcher* kept = out.variant_kept ? &*variant : this;
  result.local_rigidity = kept->map_rigidity(result);
  return out;
}

MatchResult Matcher::finish(RunPair&& pair, GeodesicRows* final_target_rows) const {
  MatchResult& result = pair.result;
  GeodesicRows& rows = pair.rows;
  const Matcher* kept = pair.variant_kept ? &*pair.variant : this;
  // Last, the kept map placed again by the part's distance bounds: after the runs (and the rigid
  // twin, by this rigidity) were compared; its rigidity, orientation and coverage, which the
  // confidence is estimated from, stay the map's before (docs/algorithm.md, Partial shapes). So is
  // its surface fit (measured here unless the runs' comparisons measured it already).
  kept->surface_fit_of(result);
  kept->replace_part_map(rows, result);
  if (landmarks_of_full_) {
    keep_landmarks(result);
    rows = GeodesicRows{};
  }
  if (final_target_rows) *final_target_rows = swapped_ ? GeodesicRows{} : std::move(rows);
  to_caller_direction(result);
  // Indices into the re-sampled whole's samples, not the target's as prepared: not reported.
  if (kept->whole_) result.ga_target_samples.clear();
  result.outlier_factor = options_.outlier_factor;
  result.outliers = mark_outliers(result.matches, options_.outlier_factor);
  assess_confidence(result, options_.landmarks_only ? ConfidenceModel::kPhiLandmarks : ConfidenceModel::kFullMatch);
  // A second run's preparation is inside run's own time (it overlaps the first run).
  result.times.total = since(pair.t0) + resample_seconds_;
  return std::move(result);
}

}  // namespace isocorr
