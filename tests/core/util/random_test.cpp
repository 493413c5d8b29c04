// The seeded generator every random choice draws from: reproducible, portable, unbiased enough.
#include "isocorr/util/random.h"

#include <gtest/gtest.h>

#include <set>
#include <vector>

namespace isocorr {
namespace {

TEST(Random, TheSameSeedGivesTheSameStreamAndOthersDiffer) {
  Rng a(7), b(7), c(8);
  std::vector<std::uint64_t> xa, xb, xc;
  for (int i = 0; i < 100; ++i) {
    xa.push_back(a());
    xb.push_back(b());
    xc.push_back(c());
  }
  EXPECT_EQ(xa, xb);
  EXPECT_NE(xa, xc);
}

TEST(Random, TheStreamIsPortable) {
  // splitmix64-seeded xoshiro256**: these words are fixed by the algorithms, not by a standard
  // library, so results computed elsewhere from the same seed stay the same.
  std::uint64_t state = 0;
  EXPECT_EQ(splitmix64(state), 0xe220a8397b1dcdafULL);
  Rng rng(0);
  EXPECT_EQ(rng(), 0x99ec5f36cb75f2b4ULL);
  EXPECT_EQ(rng(), 0xbf6e1f784956452aULL);
  EXPECT_EQ(rng(), 0x1a5f849d4933e6e0ULL);
}

TEST(Random, BoundedDrawsStayInRangeAndCoverIt) {
  Rng rng(3);
  std::vector<int> counts(7, 0);
  for (int i = 0; i < 70000; ++i) {
    const std::uint32_t x = rng.below(7);
    ASSERT_LT(x, 7u);
    ++counts[x];
  }
  for (int c : counts) {
    EXPECT_GT(c, 9500);  // 10000 expected; 5 sigma is ~460
    EXPECT_LT(c, 10500);
  }
  for (int i = 0; i < 1000; ++i) {
    const std::uint32_t y = rng.between(5, 9);
    EXPECT_GE(y, 5u);
    EXPECT_LE(y, 9u);
    const double u = rng.uniform();
    EXPECT_GE(u, 0.0);
    EXPECT_LT(u, 1.0);
  }
  EXPECT_EQ(rng.between(4, 4), 4u);
}

TEST(Random, DerivedSeedsAreDistinctPerIndex) {
  std::set<std::uint64_t> seen;
  for (std::uint64_t a = 0; a < 50; ++a) {
    for (std::uint64_t b = 0; b < 50; ++b) seen.insert(derive_seed(1, a, b));
  }
  EXPECT_EQ(seen.size(), 2500u);
  EXPECT_NE(derive_seed(1, 2), derive_seed(2, 2));
  EXPECT_EQ(derive_seed(5, 3, 4), derive_seed(5, 3, 4));
}

}  // namespace
}  // namespace isocorr
