#include "isocorr/sampling/farthest_point_sampling.h"

#include <algorithm>
#include <atomic>

#include "isocorr/util/parallel.h"

namespace isocorr {

std::uint32_t extreme_probe(const EdgeGraph& graph, std::span<const Vec3> positions) {
  std::uint32_t first = 0;
  while (!graph.in_largest_component(first)) ++first;
  if (positions.size() != graph.n_vertices()) return first;
  double c[3] = {0, 0, 0};
  std::size_t count = 0;
  for (std::uint32_t v = 0; v < positions.size(); ++v) {
    if (!graph.in_largest_component(v)) continue;
    for (int k = 0; k < 3; ++k) c[k] += positions[v][static_cast<std::size_t>(k)];
    ++count;
  }
  for (double& x : c) x /= static_cast<double>(count);
  std::uint32_t best = first;
  double far = -1;
  for (std::uint32_t v = 0; v < positions.size(); ++v) {
    if (!graph.in_largest_component(v)) continue;
    const auto& p = positions[v];
    const double d = (p[0] - c[0]) * (p[0] - c[0]) + (p[1] - c[1]) * (p[1] - c[1]) + (p[2] - c[2]) * (p[2] - c[2]);
    if (d > far) {
      far = d;
      best = v;
    }
  }
  return best;
}

Result<FarthestPointSamples> farthest_point_sampling(const EdgeGraph& graph, std::size_t count,
                                                     const CancelToken* cancel,
                                                     std::span<const Vec3> positions,
                                                     const DistanceSolver* solver) {
  const std::size_t n = graph.n_vertices();
  if (n == 0 || graph.n_components() == 0) return invalid_argument("mesh has no vertices");
  const std::size_t main_size = graph.component_size(0);
  if (count > main_size) {
    return invalid_argument("asked for " + std::to_string(count) +
                            " samples, but the largest connected component has only " +
                            std::to_string(main_size) + " vertices");
  }
  FarthestPointSamples out;
  out.rows = GeodesicRows(n);
  if (count == 0) return out;
  out.rows.reserve(count);
  DijkstraWorkspace work;

  const std::uint32_t probe = extreme_probe(graph, positions);
  out.start_row.resize(n);
  if (solver) {
    solver->distances(graph, probe, out.start_row);
  } else {
    dijkstra(graph, probe, out.start_row, work);
  }

  // min_dist[v]: distance from v to the nearest chosen sample; -1 outside the largest
  // component so those vertices are never chosen.
  std::vector<float> min_dist(n);
  for (std::size_t v = 0; v < n; ++v) {
    min_dist[v] = graph.in_largest_component(static_cast<std::uint32_t>(v)) ? out.start_row[v] : -1.0f;
  }
  const auto stopped = [&] { return cancel && cancel->stop_requested(); };
  const auto stop_error = [&] {
    return Error{cancel->cancelled() ? ErrorCode::kCancelled : ErrorCode::kDeadlineExceeded, "sampling stopped"};
  };
  const auto farthest = [&] {
    return static_cast<std::uint32_t>(std::max_element(min_dist.begin(), min_dist.end()) - min_dist.begin());
  };
  if (solver && solver->method() != GeodesicMethod::kDijkstra) {
    // Any solver: one full row per sample, each lowering min_dist.
    for (std::size_t s = 0; s < count; ++s) {
      if (stopped()) return stop_error();
      out.rows.compute(graph, *solver, farthest());
      const auto row = out.rows.row(s);
      for (std::size_t v = 0; v < n; ++v) {
        // The probe is not a sample: after the first pick, distances are to samples only.
        if (min_dist[v] >= 0.0f) min_dist[v] = s == 0 ? row[v] : std::min(min_dist[v], row[v]);
      }
    }
    return out;
  }
  // Dijkstra: the first sample's full row replaces the probe's; each next sample only lowers
  // min_dist where it is nearer (dijkstra_lower, a small region once samples are dense), and the
  // full rows of samples 1.. are computed afterwards, in parallel (each row on its own, so the
  // result does not depend on the thread count).
  std::vector<std::uint32_t> chosen{farthest()};
  out.rows.compute(graph, chosen[0], work);
  const auto first = out.rows.row(0);
  for (std::size_t v = 0; v < n; ++v) {
    if (min_dist[v] >= 0.0f) min_dist[v] = first[v];
  }
  while (chosen.size() < count) {
    if (stopped()) return stop_error();
    chosen.push_back(farthest());
    dijkstra_lower(graph, chosen.back(), min_dist, work);
  }
  for (std::size_t s = 1; s < count; ++s) out.rows.append(chosen[s]);
  std::atomic<std::size_t> next{1};
  const unsigned threads = default_thread_count();
  parallel_for(threads, threads, [&](std::size_t, std::size_t) {
    DijkstraWorkspace own;
    for (std::size_t s = next++; s < count; s = next++) {
      if (stopped()) return;
      dijkstra(graph, chosen[s], out.rows.mutable_row(s), own);
    }
  });
  if (stopped()) return stop_error();
  return out;
}

}  // namespace isocorr
