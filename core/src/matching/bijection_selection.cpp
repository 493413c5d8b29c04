#include "isocorr/matching/bijection_selection.h"

#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <optional>

#include "isocorr/ga/correspondence_problem.h"
#include "isocorr/refinement/linear_assignment.h"
#include "isocorr/refinement/locality_weights.h"
#include "isocorr/descriptors/orientation.h"
#include "isocorr/matching/orientation_consistency.h"
#include "isocorr/descriptors/orientation_signature.h"
#include "isocorr/util/parallel.h"

namespace isocorr {

namespace {

// Distance gradients of sample rows at every sample vertex of one shape, computed once per
// sample index and shared by all alternatives of phi (they permute the same extremities).
class SampleGradients {
 public:
  SampleGradients(const PreparedShape& shape, const std::vector<std::uint32_t>& sample_indices) {
    for (std::uint32_t s : sample_indices) {
      if (table_.count(s)) continue;
      table_[s] = distance_gradients(shape.mesh, shape.graph, shape.normals, shape.rows.row(s),
                                     shape.samples.vertices());
    }
  }
  std::span<const Vec3> at(std::uint32_t sample) const { return table_.at(sample); }

 private:
  std::map<std::uint32_t, std::vector<Vec3>> table_;
};

// For the first n source and m target samples (N x M row-major).
std::vector<double> mismatch_cost(const PreparedShape& source, const PreparedShape& target,
                                  const std::vector<SamplePair>& phi, double weight,
                                  const SampleGradients& gs, const SampleGradients& gt, std::size_t n,
                                  std::size_t m) {
  std::vector<std::span<const Vec3>> ls, lt;
  for (const SamplePair& p : phi) {
    ls.push_back(gs.at(p.source));
    lt.push_back(gt.at(p.target));
  }
  const auto ss = orientation_signatures_from_gradients(source.normals, ls, source.samples.vertices());
  const auto st = orientation_signatures_from_gradients(target.normals, lt, target.samples.vertices());
  const std::size_t pairs = phi.size() * (phi.size() - 1) / 2;
  std::vector<double> cost(n * m, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const float* a = ss.data() + i * pairs;
    for (std::size_t j = 0; j < m; ++j) {
      const float* b = st.data() + j * pairs;
      // Signs differ exactly when a b <= 0 with one of them positive; branch-free so that
      // the loop vectorises (the signatures are never NaN).
      float mismatch = 0;
      for (std::size_t p = 0; p < pairs; ++p) {
        const bool differ = (a[p] > 0) != (b[p] > 0);
        mismatch += differ ? std::min(std::abs(a[p]), std::abs(b[p])) : 0.0f;
      }
      cost[i * m + j] = weight * mismatch / static_cast<double>(pairs);
    }
  }
  return cost;
}

std::vector<std::uint32_t> sources_of(const std::vector<SamplePair>& phi, bool target) {
  std::vector<std::uint32_t> out;
  for (const SamplePair& p : phi) out.push_back(target ? p.target : p.source);
  return out;
}

}  // namespace

std::vector<double> orientation_mismatch_cost(const PreparedShape& source, const PreparedShape& target,
                                              const std::vector<SamplePair>& phi, double weight) {
  if (!source.normals.trusted || !target.normals.trusted || phi.size() < 2 || weight <= 0) return {};
  const SampleGradients gs(source, sources_of(phi, false)), gt(target, sources_of(phi, true));
  return mismatch_cost(source, target, phi, weight, gs, gt, source.samples.size(), target.samples.size());
}

namespace {

// sum_l w[l] |a[l] - b[l]| (w null: all 1), in eight float partial sums the compiler can keep
// in one vector register: this inner loop is most of the choice of phi.
double abs_difference_sum(const float* a, const float* b, const float* w, std::size_t n) {
  constexpr std::size_t kLanes = 8;
  float lanes[kLanes] = {};
  std::size_t l = 0;
  for (; l + kLanes <= n; l += kLanes) {
    for (std::size_t q = 0; q < kLanes; ++q) {
      const float d = std::abs(a[l + q] - b[l + q]);
      lanes[q] += w ? w[l + q] * d : d;
    }
  }
  double sum = 0;
  for (; l < n; ++l) sum += (w ? w[l] : 1.0f) * std::abs(a[l] - b[l]);
  for (float x : lanes) sum += x;
  return sum;
}

// abs_difference_sum in AVX2: the same eight lanes in one register (lane q sums the l = q mod 8
// terms in order), the same products (AVX2 alone does not fuse them with the adds), then the
// same tail and the same final sum: the same value bit for bit.
__attribute__((target("avx2"), always_inline)) inline double abs_difference_sum_avx2(const float* a, const float* b,
                                                                                     const float* w, std::size_t n) {
  const __m256 sign = _mm256_set1_ps(-0.0f);
  __m256 acc = _mm256_setzero_ps();
  std::size_t l = 0;
  for (; l + 8 <= n; l += 8) {
    __m256 d = _mm256_andnot_ps(sign, _mm256_sub_ps(_mm256_loadu_ps(a + l), _mm256_loadu_ps(b + l)));
    if (w) d = _mm256_mul_ps(_mm256_loadu_ps(w + l), d);
    acc = _mm256_add_ps(acc, d);
  }
  float lanes[8];
  _mm256_storeu_ps(lanes, acc);
  double sum = 0;
  for (; l < n; ++l) sum += (w ? w[l] : 1.0f) * std::abs(a[l] - b[l]);
  for (float x : lanes) sum += x;
  return sum;
}

// sums[i] = abs_difference_sum(row i of the n x n matrix s, mapped, row i of w or null), every i:
// the baseline and the AVX2 build (picked by row_sums_for_cpu, the same values).
using RowSums = void (*)(const float* s, const float* mapped, const float* w, std::size_t n, double* sums);
// (Separate loops with and without weights, so that each inlined sum knows which it is.)
void row_sums_baseline(const float* s, const float* mapped, const float* w, std::size_t n, double* sums) {
  if (!w) {
    for (std::size_t i = 0; i < n; ++i) sums[i] = abs_difference_sum(s + i * n, mapped, nullptr, n);
  } else {
    for (std::size_t i = 0; i < n; ++i) sums[i] = abs_difference_sum(s + i * n, mapped, w + i * n, n);
  }
}
__attribute__((target("avx2"))) void row_sums_avx2(const float* s, const float* mapped, const float* w, std::size_t n,
                                                   double* sums) {
  if (!w) {
    for (std::size_t i = 0; i < n; ++i) sums[i] = abs_difference_sum_avx2(s + i * n, mapped, nullptr, n);
  } else {
    for (std::size_t i = 0; i < n; ++i) sums[i] = abs_difference_sum_avx2(s + i * n, mapped, w + i * n, n);
  }
}
RowSums row_sums_for_cpu() { return __builtin_cpu_supports("avx2") ? row_sums_avx2 : row_sums_baseline; }

// One cost, the value row_sums gives it: abs_difference_sum of row i of s against `mapped`.
using OneSum = double (*)(const float* a, const float* b, const float* w, std::size_t n);
__attribute__((target("avx2"))) double one_sum_avx2(const float* a, const float* b, const float* w, std::size_t n) {
  return abs_difference_sum_avx2(a, b, w, n);
}
OneSum one_sum_for_cpu() { return __builtin_cpu_supports("avx2") ? one_sum_avx2 : abs_difference_sum; }

// A cost no assignment takes while a finite one is left, small enough for finite potentials.
constexpr double kForbiddenCost = 1e30;

// Each source sample's normaliser of its weighted sum: the sum of its locality weights (n - 1
// when uniform, weights empty; 1 where they sum to nothing). O(n^2).
std::vector<double> weight_sums(std::span<const float> weights, std::size_t n) {
  std::vector<double> sums(n, static_cast<double>(n - 1));
  if (weights.empty()) return sums;
  for (std::size_t i = 0; i < n; ++i) {
    double s = 0;
    for (std::size_t l = 0; l < n; ++l) s += weights[i * n + l];
    sums[i] = s > 0 ? s : 1.0;
  }
  return sums;
}

// refine_assignment with each sample among the `per_match` nearest target samples of its image
// (per_match < M): the costs computed are refine_assignment's (the same function of the same
// floats), the rest forbidden. The map itself stays possible, so an assignment always exists.
std::vector<std::uint32_t> refine_assignment_nearest(const SampleSet& source, const SampleSet& target,
                                                     std::vector<std::uint32_t> pi, std::span<const double> extra,
                                                     std::uint32_t rounds, std::span<const float> weights,
                                                     std::size_t per_match, unsigned threads) {
  const std::size_t n = source.size(), m = std::max(source.size(), target.size());
  const unsigned n_threads = threads == 0 ? default_thread_count() : threads;
  const std::vector<double> weight_sum = weight_sums(weights, n);
  static const OneSum one_sum = one_sum_for_cpu();
  std::vector<double> cost(n * m);
  // mapped[j * n + l] = D_t(j, pi[l]): every target row reordered by the map, once a round.
  std::vector<float> mapped(m * n);
  for (std::uint32_t r = 0; r < rounds; ++r) {
    parallel_for(m, n_threads, [&](std::size_t b, std::size_t e) {
      for (std::size_t j = b; j < e; ++j) {
        const auto rt = target.row(j);
        float* out = mapped.data() + j * n;
        for (std::size_t l = 0; l < n; ++l) out[l] = rt[pi[l]];
      }
    });
    parallel_for(n, n_threads, [&](std::size_t b, std::size_t e) {
      std::vector<std::uint32_t> order(m);
      for (std::size_t i = b; i < e; ++i) {
        const auto own = target.row(pi[i]);
        std::iota(order.begin(), order.end(), 0u);
        const std::uint32_t self = pi[i];
        const auto closer = [&own, self](std::uint32_t a, std::uint32_t c) {
          if ((a == self) != (c == self)) return a == self;
          return own[a] < own[c] || (own[a] == own[c] && a < c);
        };
        std::nth_element(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(per_match - 1), order.end(), closer);
        double* out = cost.data() + i * m;
        std::fill(out, out + m, kForbiddenCost);
        const float* s_row = source.row(0).data() + i * n;
        const float* w_row = weights.empty() ? nullptr : weights.data() + i * n;
        for (std::size_t k = 0; k < per_match; ++k) {
          const std::uint32_t j = order[k];
          const float* row = mapped.data() + std::size_t{j} * n;
          double sum = one_sum(s_row, row, w_row, n);
          if (weights.empty()) sum -= std::abs(s_row[i] - row[i]);
          out[j] = sum / weight_sum[i] + (extra.empty() ? 0.0 : extra[i * m + j]);
        }
      }
    });
    auto next = m == n ? linear_assignment(cost, n) : linear_assignment(cost, n, m);
    if (next == pi) break;
    pi = std::move(next);
  }
  return pi;
}

}  // namespace

std::vector<std::uint32_t> refine_assignment(const SampleSet& source, const SampleSet& target,
                                             std::vector<std::uint32_t> pi,
                                             std::span<const double> extra, std::uint32_t rounds,
                                             std::span<const float> weights,
                                             const AssignmentRefinementOptions& options) {
  const std::size_t n = source.size(), m = std::max(source.size(), target.size());
  const std::size_t per_match = options.max_targets_per_match;
  if (per_match > 0 && per_match < m) {
    return refine_assignment_nearest(source, target, std::move(pi), extra, rounds, weights, per_match,
                                     options.threads);
  }
  std::vector<double> cost(n * m);
  std::vector<float> mapped(n);
  // Normaliser of each source sample's weighted sum (n - 1 when uniform).
  const std::vector<double> weight_sum = weight_sums(weights, n);
  static const RowSums row_sums = row_sums_for_cpu();
  std::vector<double> sums(n);
  for (std::uint32_t r = 0; r < rounds; ++r) {
    for (std::size_t j = 0; j < m; ++j) {
      // Row j of the target matrix, reordered by the map: mapped[l] = D_t(j, pi[l]).
      const auto rt = target.row(j);
      for (std::size_t l = 0; l < n; ++l) mapped[l] = rt[pi[l]];
      // With weights, w[i] = 0 excludes the match itself.
      row_sums(source.row(0).data(), mapped.data(), weights.empty() ? nullptr : weights.data(), n, sums.data());
      for (std::size_t i = 0; i < n; ++i) {
        double sum = sums[i];
        // Uniform: l = i contributes |0 - D_t(j, pi[i])|: excluded, as Eq. 2 excludes the match itself.
        if (weights.empty()) sum -= std::abs(source.row(i)[i] - mapped[i]);
        cost[i * m + j] = sum / weight_sum[i] + (extra.empty() ? 0.0 : extra[i * m + j]);
      }
    }
    auto next = m == n ? linear_assignment(cost, n) : linear_assignment(cost, n, m);
    if (next == pi) break;
    pi = std::move(next);
  }
  return pi;
}

namespace {

// Chooses the finalist with the lowest score and records the relative gap to the best other
// finite one (first lowest on ties).
template <typename Score>
void choose_lowest(BijectionChoice& choice, const std::vector<std::size_t>& finalists, Score score) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t k : finalists) {
    if (score(k) < best) {
      best = score(k);
      choice.chosen = k;
    }
  }
  for (std::size_t k : finalists) {
    if (k != choice.chosen && std::isfinite(score(k)) && best > 0) {
      choice.runner_up_gap = std::min(choice.runner_up_gap, (score(k) - best) / best);
    }
  }
}

}  // namespace

namespace {

BijectionChoice choose_on(const SelectionInput& input, const SelectionOptions& options,
                          const AdaptiveSamplingOptions& screening, const MatchContext& context) {
  const SampleSet& source = input.source;
  const SampleSet& target = input.target;
  const std::vector<BijectionCandidate>& candidates = input.candidates;
  const PreparedShape* source_shape = input.source_shape;
  const PreparedShape* target_shape = input.target_shape;
  BijectionChoice choice;
  const bool shapes = source_shape && target_shape;
  choice.orientation_used = shapes && source_shape->normals.trusted && target_shape->normals.trusted;
  const std::size_t n = source.size(), m = candidates.size();
  choice.scores.resize(m);
  const auto weights = locality_weights(source, context.locality);
  const std::vector<float>* source_profiles = shapes ? &source_shape->sample_profiles : nullptr;
  const std::vector<float>* target_profiles =
      context.target_profiles ? context.target_profiles.get() : shapes ? &target_shape->sample_profiles : nullptr;
  const double profile_diameter = context.target_profiles ? context.profile_diameter : shapes ? target_shape->diameter : 0;
  // Every alternative matches the same extremities: their gradients are computed once.
  const bool orient = choice.orientation_used && options.orientation_weight > 0;
  std::optional<SampleGradients> gradients[2];
  if (orient) {
    std::vector<std::uint32_t> ext[2];
    for (const BijectionCandidate& c : candidates) {
      if (c.pairs.size() < 2) continue;
      for (const SamplePair& p : c.pairs) {
        ext[0].push_back(p.source);
        ext[1].push_back(p.target);
      }
    }
    gradients[0].emplace(*source_shape, ext[0]);
    gradients[1].emplace(*target_shape, ext[1]);
  }
  std::vector<std::vector<std::uint32_t>>& maps = choice.maps;
  maps.resize(m);
  choice.weighted_maps.resize(m);
  // One alternative at a time to whichever thread is free: their refinements stop after
  // different numbers of rounds.
  parallel_for_dynamic(m, context.threads, 1, [&](std::size_t b, std::size_t e) {
    const std::size_t targets = target.size();
    std::vector<double> cost(n * targets);
    for (std::size_t k = b; k < e; ++k) {
      const auto extra = orient && candidates[k].pairs.size() >= 2 ? mismatch_cost(*source_shape, *target_shape, candidates[k].pairs,
                                                options.orientation_weight, *gradients[0], *gradients[1], n, targets)
                                : std::vector<double>{};
      CorrespondenceProblem problem(source, target, candidates[k].pairs, context.tau, extra);
      for (std::uint32_t i = 0; i < n; ++i) {
        for (std::uint32_t j = 0; j < targets; ++j) cost[i * targets + j] = problem.cost(i, j);
      }
      const auto start = targets == n ? linear_assignment(cost, n) : linear_assignment(cost, n, targets);
      auto pi = refine_assignment(source, target, start, extra, options.refinement_rounds);
      CandidateScore& score = choice.scores[k];
      score.pairs_d_iso = candidates[k].d_iso;
      const auto d = per_match_d_iso(source, target, pi);
      score.map_d_iso = std::accumulate(d.begin(), d.end(), 0.0) / static_cast<double>(n);
      // The locality-weighted distortion is scored on a map refined with the same weights; the
      // uniformly refined map stays the one whose orientation and disk areas are compared.
      if (weights.empty()) {
        score.weighted_d_iso = score.map_d_iso;
        choice.weighted_maps[k] = pi;
      } else {
        choice.weighted_maps[k] = refine_assignment(source, target, start, extra, options.refinement_rounds, weights);
        score.weighted_d_iso = weighted_map_d_iso(source, target, choice.weighted_maps[k], weights);
      }
      score.score = score.weighted_d_iso;
      if (!extra.empty()) {
        double o = 0;
        for (std::size_t i = 0; i < n; ++i) o += extra[i * target.size() + pi[i]];
        score.score += o / static_cast<double>(n);
        std::vector<std::uint32_t> target_of(n);
        for (std::size_t i = 0; i < n; ++i) target_of[i] = target.vertex(pi[i]);
        score.orientation = orientation_consistency(source_shape->mesh, source_shape->normals, source,
                                                    target_shape->mesh, target_shape->normals, target_of);
      }
      if (shapes) {
        std::vector<float> mapped;
        mapped.reserve(n * std::size(kDiskProfileRadii));
        for (std::size_t i = 0; i < n; ++i) {
          const std::size_t j = pi[i] * std::size(kDiskProfileRadii);
          mapped.insert(mapped.end(), target_profiles->begin() + static_cast<std::ptrdiff_t>(j),
                        target_profiles->begin() + static_cast<std::ptrdiff_t>(j + std::size(kDiskProfileRadii)));
        }
        score.area_mismatch = disk_profile_mismatch(*source_profiles, mapped);
      }
      maps[k] = std::move(pi);
    }
  });

  // Finalists: the orientation-keeping candidates (all, when none keeps it or it is unknown)
  // whose score is close to the best of them.
  std::vector<std::size_t> pool;
  for (std::size_t k = 0; k < m; ++k) {
    if (!choice.orientation_used || choice.scores[k].orientation >= kReversedBelow) pool.push_back(k);
  }
  if (pool.empty()) {
    pool.resize(m);
    std::iota(pool.begin(), pool.end(), std::size_t{0});
  }
  std::stable_sort(pool.begin(), pool.end(),
                   [&](std::size_t a, std::size_t b) { return choice.scores[a].score < choice.scores[b].score; });
  const double limit = choice.scores[pool.front()].score * options.finalist_ratio;
  // Finalists must lead to different maps: alternatives of phi that differ only in how the
  // unmatched extremities are ordered, or that the refinement pulled into the same basin,
  // would otherwise crowd out the real alternatives.
  auto same_map = [&](std::size_t a, std::size_t b) {
    std::size_t same = 0;
    for (std::size_t i = 0; i < n; ++i) same += maps[a][i] == maps[b][i];
    return same * 2 > n;
  };
  std::vector<std::size_t> finalists;
  for (std::size_t k : pool) {
    if (finalists.size() >= std::max<std::size_t>(1, options.max_finalists) || choice.scores[k].score > limit) break;
    if (std::none_of(finalists.begin(), finalists.end(), [&](std::size_t f) { return same_map(f, k); })) {
      finalists.push_back(k);
    }
  }
  choice.chosen = finalists.front();
  choice.finalists = finalists;
  if (!shapes || finalists.size() == 1) return choice;
  std::uint32_t sweeps = options.screening_sweeps;
  if (sweeps == 0) {
    // No screening: the refined maps themselves, with the area term, decide — unless that
    // choice is ambiguous and ambiguous pairs are to be screened.
    choose_lowest(choice, finalists, [&](std::size_t k) {
      return choice.scores[k].weighted_d_iso + options.area_weight * choice.scores[k].area_mismatch;
    });
    if (options.ambiguous_screening_sweeps == 0 || !(choice.runner_up_gap < options.ambiguity_threshold)) {
      return choice;
    }
    sweeps = options.ambiguous_screening_sweeps;
    choice.screened_because_ambiguous = true;
    choice.runner_up_gap = std::numeric_limits<double>::infinity();
  }
  choice.finalist_targets.resize(finalists.size());

  // Screening: a short adaptive-sampling run per finalist; the lowest D_iso wins.
  const auto screen = [&](std::size_t f, unsigned threads) {
    const std::size_t k = finalists[f];
    GeodesicRows rows(target_shape->rows.n_vertices());
    rows.reserve(n);
    for (std::size_t i = 0; i < n; ++i) rows.append(target_shape->rows.source(maps[k][i]), target_shape->rows.row(maps[k][i]));
    auto run = adaptive_sampling({.source = source,
                                  .target_graph = target_shape->graph,
                                  .target_diameter = target_shape->diameter * context.target_scale,
                                  .target_rows = std::move(rows),
                                  .solver = &target_shape->solver,
                                  .weights = weights},
                                 screening, {.threads = threads, .cancel = context.cancel}, {.max_sweeps = sweeps});
    if (run) {
      choice.scores[k].screened_d_iso = run->weighted_d_iso_after;
      choice.scores[k].screened_area_mismatch = disk_profile_mismatch(
          *source_profiles, disk_area_profiles(target_shape->vertex_areas, run->target_rows, profile_diameter));
      choice.finalist_targets[f] = run->target_vertices;
      if (choice.orientation_used) {
        choice.scores[k].screened_orientation =
            orientation_consistency(source_shape->mesh, source_shape->normals, source, target_shape->mesh,
                                    target_shape->normals, run->target_vertices);
      }
    }
  };
  // Whole rounds of one finalist per thread, each run on its thread; the finalists left over
  // (three on two threads) one after another on all threads, so that no thread screens two
  // while another waits. A run's result does not depend on its threads (adaptive_sampling.h).
  const unsigned threads = context.threads == 0 ? default_thread_count() : context.threads;
  const std::size_t count = finalists.size();
  const std::size_t solo = count > threads ? count - count % threads : count;
  parallel_for_dynamic(solo, threads, 1, [&](std::size_t b, std::size_t e) {
    for (std::size_t f = b; f < e; ++f) screen(f, 1);
  });
  for (std::size_t f = solo; f < count; ++f) screen(f, threads);
  choose_lowest(choice, finalists, [&](std::size_t k) {
    const CandidateScore& sc = choice.scores[k];
    if (!std::isfinite(sc.screened_d_iso)) return std::numeric_limits<double>::infinity();
    return sc.screened_d_iso + options.area_weight * sc.screened_area_mismatch;
  });
  return choice;
}

}  // namespace

BijectionChoice choose_bijection(const SelectionInput& input, const SelectionOptions& options,
                                 const AdaptiveSamplingOptions& screening, const MatchContext& context) {
  const std::size_t n = input.source.size(), m = input.target.size();
  std::size_t ks = options.max_samples == 0 ? n : std::min(n, options.max_samples);
  // The target's prefix in proportion (a whole sampled beyond a part's N keeps its ratio).
  std::size_t kt = ks == n ? m : std::min(m, (ks * m + n - 1) / n);
  for (const BijectionCandidate& c : input.candidates) {
    for (const SamplePair& p : c.pairs) {
      ks = std::max<std::size_t>(ks, std::size_t{p.source} + 1);
      kt = std::max<std::size_t>(kt, std::size_t{p.target} + 1);
    }
  }
  kt = std::max(kt, ks);  // one-to-one into the target: at least as many target samples
  if (ks >= n && kt >= m) return choose_on(input, options, screening, context);
  const SampleSet source = input.source.prefix(ks), target = input.target.prefix(std::min(kt, m));
  return choose_on({.source = source,
                    .target = target,
                    .candidates = input.candidates,
                    .source_shape = input.source_shape,
                    .target_shape = input.target_shape},
                   options, screening, context);
}

}  // namespace isocorr
