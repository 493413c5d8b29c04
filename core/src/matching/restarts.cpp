#include "isocorr/matching/restarts.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "isocorr/matching/matcher.h"
#include "isocorr/matching/rigid_hypotheses.h"
#include "isocorr/util/random.h"

namespace isocorr {

std::uint64_t restart_seed(std::uint64_t seed, std::size_t r) {
  return r == 0 ? derive_seed(seed, kGeneticStream) : derive_seed(derive_seed(seed, kRestartStream), r);
}

std::vector<std::size_t> restart_starts(const BijectionChoice& choice, bool ambiguous, std::uint32_t restarts,
                                        bool always) {
  std::vector<std::size_t> starts{choice.chosen};
  if (restarts <= 1 || !(ambiguous || always)) return starts;
  for (std::size_t k : choice.finalists) {
    if (starts.size() >= restarts) break;
    if (k != choice.chosen) starts.push_back(k);
  }
  while (starts.size() < restarts) starts.push_back(choice.chosen);
  return starts;
}

double restart_agreement(const GeodesicRows& kept_rows, std::span<const std::uint32_t> targets, double radius) {
  std::size_t agree = 0;
  for (std::size_t i = 0; i < targets.size(); ++i) agree += kept_rows.row(i)[targets[i]] <= radius;
  return static_cast<double>(agree) / static_cast<double>(std::max<std::size_t>(1, targets.size()));
}

Result<MatchResult> Matcher::run_from_starts(const InitialStage& initial, const MatchResult& base, GeodesicRows& rows,
                                             bool keep_rows, const MatchContext& run) const {
  const auto starts =
      restart_starts(initial.choice, base.ambiguous_symmetry, options_.restarts, options_.restart_always);
  MatchResult result;
  std::vector<RestartRun> runs;
  std::vector<MatchResult> after_ga;
  std::vector<std::vector<std::uint32_t>> maps, run_targets;
  GeodesicRows kept_rows;
  double best = std::numeric_limits<double>::infinity(), ga_seconds = 0, as_seconds = 0;
  std::size_t kept = 0;
  for (std::size_t r = 0; r < starts.size(); ++r) {
    InitialStage stage = initial;
    stage.choice.chosen = starts[r];
    MatchResult attempt = base;
    if (r > 0) select_alternative(stage, attempt);
    const std::uint64_t seed = restart_seed(options_.seed, r);
    auto ga = genetic_algorithm(stage, attempt, seed, run);
    if (!ga) return ga.error();
    ga_seconds += attempt.times.genetic_algorithm;
    if (starts.size() == 1) {
      result = std::move(attempt);
      auto completed = complete(std::move(*ga), result, {.keep_rows = keep_rows}, run);
      if (!completed) return completed.error();
      rows = std::move(*completed);
      as_seconds = result.times.adaptive_sampling;
      runs.push_back({starts[r], seed, objective(result, rows), result.d_iso, 1.0});
      break;
    }
    // Ranked on a short run: re-assignment and a few adaptive-sampling sweeps.
    MatchResult probe = attempt;
    auto probe_rows = complete(*ga, probe, {.ranking = true, .keep_rows = true}, run);
    if (!probe_rows) return probe_rows.error();
    as_seconds += probe.times.adaptive_sampling;
    const double value = objective(probe, *probe_rows);
    runs.push_back({starts[r], seed, value, probe.d_iso, 1.0});
    std::vector<std::uint32_t> targets;
    for (const Match& m : probe.matches) targets.push_back(m.target_vertex);
    run_targets.push_back(std::move(targets));
    after_ga.push_back(std::move(attempt));
    maps.push_back(std::move(*ga));
    if (value < best) {
      best = value;
      kept = r;
      kept_rows = std::move(*probe_rows);
    }
  }
  if (starts.size() > 1) {
    // Agreement with the kept run's ranking map, by target distance from its rows.
    const double radius = kAgreementRadius * space_.ga_target_diameter();
    for (std::size_t r = 0; r < runs.size() && kept_rows.n_rows() == run_targets[r].size(); ++r) {
      runs[r].agreement = restart_agreement(kept_rows, run_targets[r], radius);
    }
    result = std::move(after_ga[kept]);
    auto completed = complete(std::move(maps[kept]), result, {.keep_rows = keep_rows}, run);
    if (!completed) return completed.error();
    rows = std::move(*completed);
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
  return result;
}

Result<MatchResult> Matcher::run_rigid_hypotheses(const InitialStage& initial, const MatchResult& base,
                                                  GeodesicRows& rows, bool keep_rows, const MatchContext& run) const {
  const std::size_t count = initial.phi.alternatives.size();
  // Unknown fits rank last.
  const auto rank = [](double fit) { return std::isnan(fit) ? std::numeric_limits<double>::infinity() : fit; };
  // Every hypothesis's GA, with the seed a single run's GA has: its map on the samples; the
  // others than phi's own choice ranked by how their patches lie on the whole's surface.
  std::vector<MatchResult> attempts(count, base);
  std::vector<std::vector<std::uint32_t>> maps(count);
  std::vector<std::pair<double, std::size_t>> order;
  double ga_seconds = 0, as_seconds = 0;
  for (std::size_t k = 0; k < count; ++k) {
    InitialStage stage = initial;
    stage.choice.chosen = k;
    select_alternative(stage, attempts[k]);
    auto ga = genetic_algorithm(stage, attempts[k], restart_seed(options_.seed, 0), run);
    if (!ga) return ga.error();
    ga_seconds += attempts[k].times.genetic_algorithm;
    maps[k] = std::move(*ga);
    if (k != initial.choice.chosen) order.emplace_back(rank(map_surface_fit(attempts[k])), k);
  }
  std::stable_sort(order.begin(), order.end());
  // phi's own choice first, whatever its fit (the twin's map as it was chosen before the fit
  // judged).
  if (initial.choice.chosen < count) order.insert(order.begin(), {0.0, initial.choice.chosen});
  MatchResult result;
  double best = std::numeric_limits<double>::infinity();
  bool kept = false;
  for (std::size_t q = 0; q < std::min(kRigidCompletions, order.size()); ++q) {
    const std::size_t k = order[q].second;
    MatchResult attempt = attempts[k];
    auto completed = complete(maps[k], attempt, {.keep_rows = keep_rows}, run);
    if (!completed) return completed.error();
    as_seconds += attempt.times.adaptive_sampling;
    attempt.surface_fit = map_surface_fit(attempt);  // the completed map's, kept with it
    const double fit = rank(attempt.surface_fit);
    if (!kept || fit < best) {
      kept = true;
      best = fit;
      result = std::move(attempt);
      rows = std::move(*completed);
    }
  }
  result.objective = rows.n_rows() == result.matches.size() ? objective(result, rows) : 0.0;
  result.times.genetic_algorithm = ga_seconds;
  result.times.adaptive_sampling = as_seconds;
  return result;
}

}  // namespace isocorr
