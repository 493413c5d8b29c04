#include "isocorr/matching/outliers.h"

#include "isocorr/matching/correspondence.h"

namespace isocorr {

std::size_t mark_outliers(std::span<Match> matches, double factor) {
  double mean = 0;
  for (const Match& m : matches) mean += m.d_iso;
  if (!matches.empty()) mean /= static_cast<double>(matches.size());
  std::size_t count = 0;
  for (Match& m : matches) {
    m.outlier = factor > 0 && mean > 0 && m.d_iso > factor * mean;
    count += m.outlier ? 1 : 0;
  }
  return count;
}

}  // namespace isocorr
