#include "isocorr/refinement/candidate_refinement.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include "isocorr/refinement/linear_assignment.h"
#include "isocorr/refinement/locality_weights.h"
#include "isocorr/util/parallel.h"

namespace isocorr {
namespace {

// The cost of a candidate a match may not take: larger than any sum of weighted differences,
// small enough that the assignment's potentials stay finite.
constexpr double kForbidden = 1e30;

// Four candidates' sums over a match's terms: sum[k] = sum_t w[t] |ds[t] - d_k[terms[t]]|, each
// in ascending t. Compiled for the baseline (a scalar sum per candidate) and for AVX2 (the four
// sums in the lanes of one register); both make the same double operations in the same order
// for each sum (no fused multiply-add), so the sums are the same bit for bit. O(count).
using FourSums = void (*)(const double* const d[4], const std::uint32_t* terms, const double* w, const double* ds,
                          std::size_t count, double sum[4]);
void four_sums_baseline(const double* const d[4], const std::uint32_t* terms, const double* w, const double* ds,
                        std::size_t count, double sum[4]) {
  double s0 = 0, s1 = 0, s2 = 0, s3 = 0;
  for (std::size_t t = 0; t < count; ++t) {
    const std::uint32_t l = terms[t];
    s0 += w[t] * std::abs(ds[t] - d[0][l]);
    s1 += w[t] * std::abs(ds[t] - d[1][l]);
    s2 += w[t] * std::abs(ds[t] - d[2][l]);
    s3 += w[t] * std::abs(ds[t] - d[3][l]);
  }
  sum[0] = s0;
  sum[1] = s1;
  sum[2] = s2;
  sum[3] = s3;
}
__attribute__((target("avx2"))) void four_sums_avx2(const double* const d[4], const std::uint32_t* terms,
                                                    const double* w, const double* ds, std::size_t count,
                                                    double sum[4]) {
  using V4 = double __attribute__((vector_size(32)));
  using M4 = long long __attribute__((vector_size(32)));
  const double* const d0 = d[0];
  const double* const d1 = d[1];
  const double* const d2 = d[2];
  const double* const d3 = d[3];
  const M4 magnitude = {0x7fffffffffffffffLL, 0x7fffffffffffffffLL, 0x7fffffffffffffffLL, 0x7fffffffffffffffLL};
  V4 s = {0, 0, 0, 0};
  for (std::size_t t = 0; t < count; ++t) {
    const std::uint32_t l = terms[t];
    const V4 x = V4{ds[t], ds[t], ds[t], ds[t]} - V4{d0[l], d1[l], d2[l], d3[l]};
    const V4 a = reinterpret_cast<V4>(reinterpret_cast<M4>(x) & magnitude);  // std::abs: the sign bit cleared
    s += V4{w[t], w[t], w[t], w[t]} * a;
  }
  for (int k = 0; k < 4; ++k) sum[k] = s[k];
}
FourSums four_sums_for_cpu() { return __builtin_cpu_supports("avx2") ? four_sums_avx2 : four_sums_baseline; }

}  // namespace

Result<CandidateRefinementStats> refine_on_candidates(const CandidateRefinementInput& input, GeodesicRows& rows,
                                                      const CandidateRefinementOptions& options,
                                                      const StageContext& context) {
  const SampleSet& source = input.source;
  const EdgeGraph& graph = input.target_graph;
  const double diameter = input.target_diameter;
  const std::span<const std::uint32_t> candidates = input.candidates;
  const std::span<const float> weights = input.weights;
  const std::uint32_t max_rounds = options.max_rounds;
  const DistanceSolver* solver = input.solver;
  const unsigned threads = context.threads;
  const CancelToken* cancel = context.cancel;
  const std::size_t n = source.size();
  if (rows.n_rows() != n) return invalid_argument("candidate refinement needs one target row per match");
  if (rows.n_vertices() != graph.n_vertices()) return invalid_argument("candidate refinement: rows do not fit the mesh");
  if (!weights.empty() && weights.size() != n * n) return invalid_argument("candidate refinement weights must be N x N");
  if (!(diameter > 0)) return invalid_argument("candidate refinement needs a positive diameter");

  // Candidate set: the matches' own vertices first (so that staying is always possible), then
  // the given vertices that are reachable and not already in.
  std::vector<std::uint8_t> taken(graph.n_vertices(), 0);
  std::vector<std::uint32_t> pool;
  pool.reserve(n + candidates.size());
  for (std::size_t i = 0; i < n; ++i) {
    pool.push_back(rows.source(i));
    taken[rows.source(i)] = 1;
  }
  for (std::uint32_t v : candidates) {
    if (v >= graph.n_vertices()) return invalid_argument("candidate vertex " + std::to_string(v) + " is not on the mesh");
    if (taken[v] || !std::isfinite(rows.row(0)[v])) continue;
    taken[v] = 1;
    pool.push_back(v);
  }
  const std::size_t m = pool.size();
  const std::size_t per_match = options.max_candidates_per_match == 0 ? m : std::min(m, options.max_candidates_per_match);
  const unsigned n_threads = threads == 0 ? default_thread_count() : threads;
  const double inv = 1.0 / diameter;
  static const FourSums four_sums = four_sums_for_cpu();

  // The energy a round must lower: the map's locality-weighted D_iso.
  const auto energy = [&] { return weighted_map_d_iso(source, rows, diameter, weights); };

  CandidateRefinementStats stats;
  double current = energy();
  // Rows `which` of the map moved to `to`: the solver spreads them over the threads
  // (distance_solver.h); Dijkstra without one.
  const auto recompute = [&](std::span<const std::size_t> which, std::span<const std::uint32_t> to) {
    if (solver) {
      rows.recompute(which, graph, *solver, to, n_threads);
      return;
    }
    parallel_for(which.size(), n_threads, [&](std::size_t b, std::size_t e) {
      DijkstraWorkspace work;
      for (std::size_t k = b; k < e; ++k) rows.recompute(which[k], graph, to[k], work);
    });
  };
  std::vector<double> cost(n * m, 0.0);
  // at[l * m + c]: match l's row at candidate c, normalised (all candidates' costs); or the same
  // by candidate, by_candidate[c * n + l] (only the nearest candidates' costs).
  std::vector<double> at(per_match < m ? 0 : n * m), by_candidate(per_match < m ? m * n : 0);
  std::vector<std::uint32_t> vertex(rows.sources());
  for (std::uint32_t round = 0; round < max_rounds; ++round) {
    if (cancel && cancel->stop_requested()) {
      return Error{cancel->cancelled() ? ErrorCode::kCancelled : ErrorCode::kDeadlineExceeded,
                   "candidate refinement stopped"};
    }
    if (per_match >= m) {
      parallel_for(n, n_threads, [&](std::size_t b, std::size_t e) {
        for (std::size_t l = b; l < e; ++l) {
          const auto row = rows.row(l);
          double* out = at.data() + l * m;
          for (std::size_t c = 0; c < m; ++c) out[c] = row[pool[c]] * inv;
        }
      });
      parallel_for(n, n_threads, [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) {
          double* out = cost.data() + i * m;
          for (std::size_t c = 0; c < m; ++c) out[c] = 0;
          for (std::size_t l = 0; l < n; ++l) {
            if (l == i) continue;
            const double w = pair_weight(weights, n, i, l);
            if (w <= 0) continue;
            const double ds = source.distance(i, l);
            const double* d = at.data() + l * m;
            for (std::size_t c = 0; c < m; ++c) out[c] += w * std::abs(ds - d[c]);
          }
        }
      });
    } else {
      // Only the nearest candidates of each match: the same sums for those (the same terms in
      // the same order), the others forbidden. The match's own vertex is among them (distance
      // 0), so keeping the map is always possible. Read by candidate (`by_candidate`, each
      // candidate's distances to all matches in a row), four candidates at a time: the
      // rows of `at` would be read at scattered columns.
      parallel_for(m, n_threads, [&](std::size_t b, std::size_t e) {
        for (std::size_t c = b; c < e; ++c) {
          for (std::size_t l = 0; l < n; ++l) by_candidate[c * n + l] = rows.row(l)[pool[c]] * inv;
        }
      });
      parallel_for(n, n_threads, [&](std::size_t b, std::size_t e) {
        std::vector<std::uint32_t> order(m), near(per_match), terms;
        std::vector<double> w_of, ds_of, own(m);
        for (std::size_t i = b; i < e; ++i) {
          for (std::size_t c = 0; c < m; ++c) own[c] = by_candidate[c * n + i];
          std::iota(order.begin(), order.end(), 0u);
          const auto closer = [&own](std::uint32_t a, std::uint32_t c) { return own[a] < own[c] || (own[a] == own[c] && a < c); };
          std::nth_element(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(per_match - 1), order.end(), closer);
          std::copy_n(order.begin(), per_match, near.begin());
          std::sort(near.begin(), near.end());
          // The terms of match i, in ascending l as above.
          terms.clear();
          w_of.clear();
          ds_of.clear();
          for (std::size_t l = 0; l < n; ++l) {
            if (l == i) continue;
            const double w = pair_weight(weights, n, i, l);
            if (w <= 0) continue;
            terms.push_back(static_cast<std::uint32_t>(l));
            w_of.push_back(w);
            ds_of.push_back(source.distance(i, l));
          }
          double* out = cost.data() + i * m;
          std::fill(out, out + m, kForbidden);
          const std::size_t t_count = terms.size();
          std::size_t k = 0;
          for (; k + 4 <= per_match; k += 4) {
            const double* const d[4] = {by_candidate.data() + std::size_t{near[k]} * n,
                                        by_candidate.data() + std::size_t{near[k + 1]} * n,
                                        by_candidate.data() + std::size_t{near[k + 2]} * n,
                                        by_candidate.data() + std::size_t{near[k + 3]} * n};
            double sum[4];
            four_sums(d, terms.data(), w_of.data(), ds_of.data(), t_count, sum);
            for (int q = 0; q < 4; ++q) out[near[k + static_cast<std::size_t>(q)]] = sum[q];
          }
          for (; k < per_match; ++k) {
            const double* d = by_candidate.data() + std::size_t{near[k]} * n;
            double sum = 0;
            for (std::size_t t = 0; t < t_count; ++t) sum += w_of[t] * std::abs(ds_of[t] - d[terms[t]]);
            out[near[k]] = sum;
          }
        }
      });
    }
    const auto assignment = linear_assignment(cost, n, m);
    ++stats.rounds;
    std::vector<std::size_t> moved;
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t v = pool[assignment[i]];
      if (v != vertex[i]) {
        vertex[i] = v;
        moved.push_back(i);
      }
    }
    if (moved.empty()) break;
    // Moving all at once can raise the energy (each cost saw the others where they were):
    // such a round is undone and ends the refinement. The old rows are computed again then,
    // not saved first: a round is undone at most once a call, and the moves of the rounds that
    // are not would all have been copied (docs/algorithm.md, Speed). The solver's rows do not
    // depend on when or how they are computed (distance_solver.h), so the undone map is the one
    // before, byte for byte.
    std::vector<std::uint32_t> old_vertex(moved.size());
    for (std::size_t k = 0; k < moved.size(); ++k) old_vertex[k] = rows.source(moved[k]);
    std::vector<std::uint32_t> targets(moved.size());
    for (std::size_t k = 0; k < moved.size(); ++k) targets[k] = vertex[moved[k]];
    recompute(moved, targets);
    const double next = energy();
    if (!(next < current)) {
      recompute(moved, old_vertex);
      for (std::size_t k = 0; k < moved.size(); ++k) vertex[moved[k]] = old_vertex[k];
      break;
    }
    current = next;
    stats.moves += static_cast<std::uint32_t>(moved.size());
  }
  return stats;
}

}  // namespace isocorr
