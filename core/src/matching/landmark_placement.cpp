#include "isocorr/matching/landmark_placement.h"

#include <algorithm>
#include <cmath>

namespace isocorr {

std::vector<std::uint32_t> place_landmarks(const SampleSet& source, const SampleSet& target,
                                           std::span<const std::uint32_t> landmarks,
                                           std::span<const std::uint32_t> map) {
  const std::size_t n = source.size(), m = target.size();
  if (map.size() != n) return {};
  std::vector<std::uint32_t> images(landmarks.size());
  for (std::size_t k = 0; k < landmarks.size(); ++k) images[k] = map[landmarks[k]];
  std::vector<std::uint8_t> is_landmark(n, 0);
  for (std::uint32_t s : landmarks) is_landmark[s] = 1;
  std::vector<std::uint32_t> others;
  for (std::uint32_t l = 0; l < n; ++l) {
    if (!is_landmark[l]) others.push_back(l);
  }
  const std::size_t count = std::min(kPlacementAnchors, others.size());
  if (count < kMinPlacementAnchors) return images;
  const double spacing = target.median_spacing();
  std::vector<double> cost(m);
  std::vector<std::uint32_t> near;
  for (std::size_t k = 0; k < landmarks.size(); ++k) {
    const std::uint32_t s = landmarks[k];
    near = others;
    std::partial_sort(near.begin(), near.begin() + static_cast<std::ptrdiff_t>(count), near.end(),
                      [&](std::uint32_t a, std::uint32_t b) {
                        return source.distance(s, a) < source.distance(s, b) ||
                               (source.distance(s, a) == source.distance(s, b) && a < b);
                      });
    std::fill(cost.begin(), cost.end(), 0.0);
    for (std::size_t a = 0; a < count; ++a) {
      const std::uint32_t l = near[a];
      const double d = source.distance(s, l);
      const auto row = target.row(map[l]);
      for (std::size_t t = 0; t < m; ++t) cost[t] += std::abs(d - static_cast<double>(row[t]));
    }
    const auto best = static_cast<std::uint32_t>(std::min_element(cost.begin(), cost.end()) - cost.begin());
    const bool inconsistent = cost[images[k]] > kInconsistentFactor * cost[best];
    const bool far = target.distance(best, images[k]) > spacing;
    const bool free = std::find(images.begin(), images.end(), best) == images.end();
    if (inconsistent && far && free) images[k] = best;
  }
  return images;
}

}  // namespace isocorr
