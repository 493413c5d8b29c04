#include "isocorr/refinement/adaptive_sampling.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "isocorr/refinement/locality_weights.h"
#include "isocorr/util/parallel.h"

namespace isocorr {
namespace {

// Nearest and second-nearest other sample of each sample, so that the radius after moving
// one sample can be evaluated in O(N).
struct NearestTwo {
  double d1 = std::numeric_limits<double>::infinity(), d2 = std::numeric_limits<double>::infinity();
  std::uint32_t i1 = ~0u;
};

class TargetState {
 public:
  TargetState(std::size_t n, const GeodesicRows& rows, double diameter) : n_(n), m_(n * n, 0.0), near_(n) {
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t l = 0; l < n; ++l) {
        if (l != i) m_[i * n + l] = 0.5 * (rows.row(i)[rows.source(l)] + rows.row(l)[rows.source(i)]) / diameter;
      }
    }
    refresh_nearest();
  }
  double d(std::size_t i, std::size_t l) const { return m_[i * n_ + l]; }
  void set(std::size_t i, std::size_t l, double v) { m_[i * n_ + l] = m_[l * n_ + i] = v; }
  const NearestTwo& nearest(std::size_t i) const { return near_[i]; }
  void refresh_nearest() {
    for (std::size_t i = 0; i < n_; ++i) refresh_nearest(i);
  }
  // Moves of several matches as one batch: between begin_moves and end_moves, move_entry(i, l, v)
  // sets d(i, l) = d(l, i) = v for a moved match i. end_moves then refreshes the nearest two of
  // only the rows whose nearest two can have changed — the moved rows, and a row l one of whose
  // changed entries was, or became, no larger than its second-nearest distance: every other
  // row's two least values and first least index are those it had (the same as
  // refresh_nearest, bit for bit). O(N) per changed entry's row refreshed, instead of O(N^2)
  // per batch.
  void begin_moves() { dirty_.assign(n_, 0); }
  void move_entry(std::size_t i, std::size_t l, double v) {
    const double d2 = near_[l].d2;  // row l's, as before the batch unless row l is dirty already
    if (!(m_[l * n_ + i] > d2) || !(v > d2)) dirty_[l] = 1;
    dirty_[i] = 1;
    set(i, l, v);
  }
  void end_moves() {
    for (std::size_t l = 0; l < n_; ++l) {
      if (dirty_[l]) refresh_nearest(l);
    }
  }
  double radius() const {
    double s = 0;
    for (const auto& t : near_) s += t.d1;
    return s / static_cast<double>(n_);
  }

 private:
  std::size_t n_;
  std::vector<double> m_;
  std::vector<NearestTwo> near_;
  std::vector<std::uint8_t> dirty_;  // rows touched by the current batch of moves

  void refresh_nearest(std::size_t i) {
    NearestTwo t;
    for (std::size_t l = 0; l < n_; ++l) {
      if (l == i) continue;
      const double v = m_[i * n_ + l];
      if (v < t.d1) {
        t.d2 = t.d1;
        t.d1 = v;
        t.i1 = static_cast<std::uint32_t>(l);
      } else if (v < t.d2) {
        t.d2 = v;
      }
    }
    near_[i] = t;
  }
};

double source_radius(const SampleSet& s) {
  double total = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t l = 0; l < s.size(); ++l) {
      if (l != i) best = std::min(best, static_cast<double>(s.distance(i, l)));
    }
    total += best;
  }
  return total / static_cast<double>(s.size());
}

// Weighted mean of |D_s - D_t| over ordered pairs (uniform weights: Eq. 1-2).
double map_d_iso(const SampleSet& s, const TargetState& t, std::span<const float> weights = {}) {
  const std::size_t n = s.size();
  double total = 0, weight = 0;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t l = 0; l < n; ++l) {
      if (l == i) continue;
      const double w = pair_weight(weights, n, i, l);
      total += w * std::abs(s.distance(i, l) - t.d(i, l));
      weight += w;
    }
  }
  return weight > 0 ? total / weight : 0.0;
}

// One other match l's terms for every candidate c of a match: its row read at the candidates
// (times inv), added to the weighted pair term and the radius term, and the candidate's nearest
// distance lowered. O(count).
[[gnu::always_inline]] inline void candidate_terms(const float* row, const std::uint32_t* cand, std::size_t count,
                                                   double inv, double w, double s_il, double without_i,
                                                   double* pair_new, double* nearest_i, double* radius_new) {
  for (std::size_t c = 0; c < count; ++c) {
    const double dv = row[cand[c]] * inv;
    pair_new[c] += w * std::abs(s_il - dv);
    nearest_i[c] = std::min(nearest_i[c], dv);
    radius_new[c] += std::min(without_i, dv);
  }
}

// candidate_terms compiled twice: for AVX2 (four candidates a step) and for the baseline (two).
// Both make the same double operations in the same order (AVX2 alone does not fuse multiplies
// and adds), so the sums are the same bit for bit. Picked at run time by candidate_terms_for_cpu,
// not by an ifunc: a resolver runs before a sanitizer's runtime is up.
using CandidateTerms = void (*)(const float*, const std::uint32_t*, std::size_t, double, double, double, double,
                                double*, double*, double*);
__attribute__((target("avx2"))) void candidate_terms_avx2(const float* row, const std::uint32_t* cand,
                                                          std::size_t count, double inv, double w, double s_il,
                                                          double without_i, double* pair_new, double* nearest_i,
                                                          double* radius_new) {
  candidate_terms(row, cand, count, inv, w, s_il, without_i, pair_new, nearest_i, radius_new);
}
void candidate_terms_baseline(const float* row, const std::uint32_t* cand, std::size_t count, double inv, double w,
                              double s_il, double without_i, double* pair_new, double* nearest_i,
                              double* radius_new) {
  candidate_terms(row, cand, count, inv, w, s_il, without_i, pair_new, nearest_i, radius_new);
}
// best_move's prefetch of the rows it reads next: floats a cache line holds, how many rows
// ahead, and up to how many addresses a row (beyond, a visit's candidates are spread too wide
// for the hint to pay).
constexpr std::uint32_t kFloatsPerLine = 16;
constexpr std::size_t kPrefetchRows = 8;
constexpr std::size_t kMaxPrefetchedPoints = 64;

CandidateTerms candidate_terms_for_cpu() {
  return __builtin_cpu_supports("avx2") ? candidate_terms_avx2 : candidate_terms_baseline;
}

}  // namespace

Result<AdaptiveSamplingResult> adaptive_sampling(AdaptiveSamplingInput input, const AdaptiveSamplingOptions& options,
                                                 const StageContext& context, AdaptiveSamplingRun run) {
  const SampleSet& source = input.source;
  const EdgeGraph& graph = input.target_graph;
  const double diameter = input.target_diameter;
  GeodesicRows rows = std::move(input.target_rows);
  const DistanceSolver* solver = input.solver;
  const std::span<const float> weights = input.weights;
  const unsigned threads_asked = context.threads;
  ProgressSink* progress = context.progress;
  const CancelToken* cancel = context.cancel;
  const std::uint32_t max_sweeps = run.max_sweeps > 0 ? run.max_sweeps : options.max_sweeps;
  const std::size_t n = source.size();
  if (rows.n_rows() != n) return invalid_argument("adaptive sampling needs one target row per match");
  if (n < 3) return invalid_argument("adaptive sampling needs at least 3 matches");
  if (!weights.empty() && weights.size() != n * n) return invalid_argument("adaptive sampling weights must be N x N");
  const auto t0 = std::chrono::steady_clock::now();
  const double inv = 1.0 / diameter;
  double total_weight = 0;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t l = 0; l < n; ++l) total_weight += pair_weight(weights, n, i, l);
  }
  if (!(total_weight > 0)) return invalid_argument("adaptive sampling weights are all zero");
  const double pair_norm = 1.0 / total_weight;
  const double r_s = source_radius(source);

  AdaptiveSamplingResult out;
  TargetState state(n, rows, diameter);
  std::vector<std::uint32_t> vertex(rows.sources());
  std::vector<std::uint8_t> occupied(graph.n_vertices(), 0);
  for (std::uint32_t v : vertex) occupied[v] = 1;
  auto energy = [&] { return map_d_iso(source, state, weights) + options.alpha * std::abs(state.radius() - r_s); };
  out.d_iso_before = map_d_iso(source, state);
  out.energy_before = energy();
  double current_energy = out.energy_before;

  // ball[i]: the vertices match i's row puts within the search radius, ascending; it changes
  // only when match i moves (its row is recomputed), so it is found once per position instead
  // of by a scan of the whole row at every visit.
  std::vector<std::vector<std::uint32_t>> ball(n);
  std::vector<std::uint8_t> ball_ready(n, 0);
  // The best vertex for match i given the current state (vertex[i] when no candidate gains
  // more than min_gain). Reads shared state only, and writes ball[i] (each i on one thread).
  const CandidateTerms add_terms = candidate_terms_for_cpu();
  const double search_radius =
      options.radius_samples > 0 && n > options.radius_samples
          ? options.search_radius * std::sqrt(static_cast<double>(options.radius_samples) / static_cast<double>(n))
          : options.search_radius;
  auto best_move = [&](std::size_t i, std::vector<std::uint32_t>& candidates, std::vector<double>& sums,
                       std::vector<std::uint32_t>& touched) {
    candidates.clear();
    if (options.search_radius > 0) {
      if (!ball_ready[i]) {
        const auto row = rows.row(i);
        const auto limit = static_cast<float>(search_radius * diameter);
        ball[i].clear();
        for (std::uint32_t v = 0; v < row.size(); ++v) {
          if (row[v] <= limit) ball[i].push_back(v);
        }
        ball_ready[i] = 1;
      }
      for (std::uint32_t v : ball[i]) {
        if (!occupied[v]) candidates.push_back(v);
      }
    } else {
      for (const auto& nb : graph.neighbors(vertex[i])) {
        if (!occupied[nb.vertex]) candidates.push_back(nb.vertex);
      }
    }
    // Current local terms of match i.
    double pair_now = 0, radius_sum_others = 0;
    for (std::size_t l = 0; l < n; ++l) {
      if (l == i) continue;
      pair_now += pair_weight(weights, n, i, l) * std::abs(source.distance(i, l) - state.d(i, l));
      radius_sum_others += state.nearest(l).d1;
    }
    const double radius_now = (radius_sum_others + state.nearest(i).d1) / static_cast<double>(n);
    const double local_now = 2 * pair_norm * pair_now + options.alpha * std::abs(radius_now - r_s);

    double best_local = local_now - std::max(1e-12, options.min_gain);
    std::uint32_t best_vertex = vertex[i];
    // Each candidate's terms summed over l in ascending order, one row l at a time: the row is
    // read at the candidates only (nearby ids, few cache lines), not across N rows per candidate.
    const std::size_t c_count = candidates.size();
    sums.assign(3 * c_count, 0.0);
    double* pair_new = sums.data();
    double* radius_new = pair_new + c_count;
    double* nearest_i = radius_new + c_count;
    std::fill(nearest_i, nearest_i + c_count, std::numeric_limits<double>::infinity());
    const std::uint32_t* cand = candidates.data();
    // The rows are one per match, a mesh's length apart, and each is read at a few cache lines
    // only: the hardware prefetcher does not follow that, so every row waited on its misses
    // (at N = 1000 the rows are 50 MB, far beyond the cache). The lines are asked for
    // kPrefetchRows rows ahead: for each run of candidates within 16 ids, its first and last
    // (whatever a row's alignment, they cover its lines). Only loads move; no value changes.
    touched.clear();
    for (std::size_t c = 0; c < c_count; ++c) {
      if (c == 0 || cand[c] / kFloatsPerLine != cand[c - 1] / kFloatsPerLine) {
        if (c > 0 && touched.back() != cand[c - 1]) touched.push_back(cand[c - 1]);
        touched.push_back(cand[c]);
      }
    }
    if (c_count > 0 && touched.back() != cand[c_count - 1]) touched.push_back(cand[c_count - 1]);
    const bool prefetch = touched.size() <= kMaxPrefetchedPoints;
    const float* const rows_base = rows.row(0).data();
    const std::size_t stride = rows.n_vertices();
    for (std::size_t l = 0; l < n; ++l) {
      if (prefetch && l + kPrefetchRows < n) {
        const float* ahead = rows_base + (l + kPrefetchRows) * stride;
        for (std::uint32_t v : touched) __builtin_prefetch(ahead + v);
      }
      if (l == i) continue;
      const float* row = rows.row(l).data();
      const double w = pair_weight(weights, n, i, l);
      const double s_il = source.distance(i, l);
      const NearestTwo& t = state.nearest(l);
      const double without_i = t.i1 == i ? t.d2 : t.d1;
      add_terms(row, cand, c_count, inv, w, s_il, without_i, pair_new, nearest_i, radius_new);
    }
    for (std::size_t c = 0; c < c_count; ++c) {
      const double radius = (radius_new[c] + nearest_i[c]) / static_cast<double>(n);
      const double local = 2 * pair_norm * pair_new[c] + options.alpha * std::abs(radius - r_s);
      if (local < best_local) {
        best_local = local;
        best_vertex = cand[c];
      }
    }
    return best_vertex;
  };

  // Matches are visited in groups of kGroup, i0 + g ceil(N / kGroup), far apart in sampling
  // order: each member's move is chosen against the state before the group (their mutual
  // terms are kGroup - 1 of N - 1 in each local energy), then the moved members' geodesic rows
  // are recomputed together (the solver's batch call, split over the threads). The grouping is
  // fixed, so results do not depend on the thread count.
  constexpr std::size_t kGroup = 8;
  const unsigned threads = threads_asked == 0 ? default_thread_count() : threads_asked;
  std::vector<std::vector<std::uint32_t>> candidates(kGroup);
  std::vector<std::vector<double>> sums(kGroup);
  std::vector<std::vector<std::uint32_t>> touched(kGroup);
  std::vector<std::size_t> movers;
  std::vector<std::uint32_t> mover_vertices;
  const std::size_t stride = (n + kGroup - 1) / kGroup;
  // A member's choice reads only the rows, the state and the occupied vertices, which change
  // only when some match moves: `epoch` counts the groups that moved someone, and a member that
  // chose to stay at epoch e (settled[i] == e) would choose so again until the next move. Such
  // members are not evaluated again (the same result: the final sweep that confirms
  // convergence costs only the members not yet settled since the last move).
  std::uint64_t epoch = 0;
  std::vector<std::uint64_t> settled(n, ~std::uint64_t{0});
  for (std::uint32_t sweep = 1; sweep <= max_sweeps; ++sweep) {
    std::uint32_t moved = 0;
    for (std::size_t i0 = 0; i0 < stride; ++i0) {
      if (cancel && cancel->stop_requested()) {
        return Error{cancel->cancelled() ? ErrorCode::kCancelled : ErrorCode::kDeadlineExceeded,
                     "adaptive sampling stopped"};
      }
      std::size_t members[kGroup];
      std::size_t count = 0;
      for (std::size_t g = 0; g < kGroup && i0 + g * stride < n; ++g) members[count++] = i0 + g * stride;
      std::uint32_t chosen[kGroup];
      std::size_t open[kGroup];  // the members to evaluate (not settled at this epoch)
      std::size_t n_open = 0;
      for (std::size_t m = 0; m < count; ++m) {
        if (settled[members[m]] == epoch) {
          chosen[m] = vertex[members[m]];
        } else {
          open[n_open++] = m;
        }
      }
      if (n_open == 0) continue;
      // A member at a time to whichever thread is free (their candidate counts differ).
      parallel_for_dynamic(n_open, threads, 1, [&](std::size_t b, std::size_t e) {
        for (std::size_t k = b; k < e; ++k) {
          const std::size_t m = open[k];
          chosen[m] = best_move(members[m], candidates[m], sums[m], touched[m]);
        }
      });
      movers.clear();
      mover_vertices.clear();
      for (std::size_t m = 0; m < count; ++m) {
        const std::size_t i = members[m];
        const std::uint32_t v = chosen[m];
        if (v == vertex[i]) settled[i] = epoch;
        if (v == vertex[i] || occupied[v]) continue;  // no gain, or taken by an earlier member
        occupied[vertex[i]] = 0;
        occupied[v] = 1;
        vertex[i] = v;
        movers.push_back(i);
        mover_vertices.push_back(v);
      }
      if (movers.empty()) continue;
      ++epoch;
      // The solver spreads the rows over the threads (distance_solver.h).
      if (solver) {
        rows.recompute(movers, graph, *solver, mover_vertices, threads);
      } else parallel_for(movers.size(), threads, [&](std::size_t b, std::size_t e) {
        thread_local DijkstraWorkspace work;
        for (std::size_t k = b; k < e; ++k) rows.recompute(movers[k], graph, mover_vertices[k], work);
      });
      state.begin_moves();
      for (std::size_t i : movers) {
        ball_ready[i] = 0;
        for (std::size_t l = 0; l < n; ++l) {
          if (l != i) state.move_entry(i, l, rows.row(l)[vertex[i]] * inv);
        }
      }
      state.end_moves();
      moved += static_cast<std::uint32_t>(movers.size());
    }
    out.sweeps = sweep;
    out.moves += moved;
    current_energy = energy();
    if (progress) {
      AdaptiveSamplingStats stats;
      stats.iteration = run.first_sweep + sweep;
      stats.moved = moved;
      stats.energy = current_energy;
      stats.d_iso = map_d_iso(source, state);
      stats.elapsed_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      progress->adaptive_iteration(stats);
    }
    if (moved == 0) break;
  }
  out.energy_after = current_energy;
  out.d_iso_after = map_d_iso(source, state);
  out.weighted_d_iso_after = map_d_iso(source, state, weights);
  out.target_vertices = std::move(vertex);
  out.target_rows = std::move(rows);
  return out;
}

}  // namespace isocorr
