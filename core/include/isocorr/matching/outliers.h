// Optional outlier removal, as the author's code does it: a match whose distortion d_iso is
// above `factor` times the mean d_iso of all matches is an outlier. Outliers are marked, never
// silently removed; writers decide whether to leave them out and say so.
#pragma once

#include <cstddef>
#include <span>

namespace isocorr {

struct Match;

// Marks matches[i].outlier = d_iso > factor x mean d_iso (all false when factor <= 0 or the
// mean is 0) and returns how many were marked. O(N).
std::size_t mark_outliers(std::span<Match> matches, double factor);

}  // namespace isocorr
