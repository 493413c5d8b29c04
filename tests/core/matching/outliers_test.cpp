#include "isocorr/matching/outliers.h"

#include <gtest/gtest.h>

#include <vector>

#include "isocorr/matching/correspondence.h"

namespace isocorr {
namespace {

TEST(Outliers, MarksMatchesAboveFactorTimesTheMean) {
  std::vector<Match> m(10);
  for (std::size_t i = 0; i < m.size(); ++i) m[i].d_iso = 0.01;
  m[3].d_iso = 0.2;  // mean = (9 * 0.01 + 0.2) / 10 = 0.029; 3x = 0.087
  EXPECT_EQ(mark_outliers(m, 3.0), 1u);
  EXPECT_TRUE(m[3].outlier);
  EXPECT_FALSE(m[2].outlier);
  EXPECT_EQ(mark_outliers(m, 0.0), 0u);  // off: every mark cleared
  EXPECT_FALSE(m[3].outlier);
  std::vector<Match> zero(4);
  EXPECT_EQ(mark_outliers(zero, 3.0), 0u);  // a perfect map has no outliers
}

}  // namespace
}  // namespace isocorr
