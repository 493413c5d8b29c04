#include "isocorr/util/bulk_allocator.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

namespace isocorr {
namespace {

TEST(BulkAllocator, SmallAndHugeBlocksHoldWhatIsWrittenAcrossGrowth) {
  // Grows from a few bytes to past the huge-page threshold: every reallocation keeps the
  // values written before it, whichever kind of block holds them.
  std::vector<std::uint32_t, BulkAllocator<std::uint32_t>> v;
  const std::size_t count = 3 * kBulkHugePageThreshold / sizeof(std::uint32_t);
  for (std::size_t i = 0; i < count; ++i) v.push_back(static_cast<std::uint32_t>(i * 2654435761u));
  for (std::size_t i = 0; i < count; i += 4093) ASSERT_EQ(v[i], static_cast<std::uint32_t>(i * 2654435761u)) << i;
  ASSERT_EQ(v.size(), count);
  v.resize(10);
  v.shrink_to_fit();
  EXPECT_EQ(v[9], static_cast<std::uint32_t>(9 * 2654435761u));
}

TEST(BulkAllocator, HugeBlocksStartOnAHugePageBoundary) {
  BulkAllocator<float> a;
  const std::size_t n = kBulkHugePageThreshold / sizeof(float) + 1;
  float* p = a.allocate(n);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(p) % kBulkHugePageBytes, 0u);
  p[0] = 1.0f;
  p[n - 1] = 2.0f;
  EXPECT_EQ(p[0] + p[n - 1], 3.0f);
  a.deallocate(p, n);
}

TEST(BulkAllocator, AnExplicitValueIsStillWritten) {
  // Only value initialisation is skipped: a vector filled with a value holds it, in small
  // blocks and in huge ones.
  std::vector<double, BulkAllocator<double>> v(4, 1.5);
  for (double x : v) EXPECT_EQ(x, 1.5);
  v.assign(kBulkHugePageThreshold / sizeof(double) + 7, -2.0);
  for (std::size_t i = 0; i < v.size(); i += 997) ASSERT_EQ(v[i], -2.0) << i;
  EXPECT_EQ(v.back(), -2.0);
}

TEST(BulkAllocator, BlocksOfAnySizeAreWholeAndAdviceLeavesForeignBlocksIntact) {
  // Sizes around the threshold and off page multiples: every byte is usable and freed again;
  // huge-page advice on a block from elsewhere changes none of its contents.
  for (std::size_t bytes : {kBulkHugePageThreshold - 1, kBulkHugePageThreshold, kBulkHugePageThreshold + 4095,
                            5 * kBulkHugePageThreshold + 12345}) {
    BulkAllocator<unsigned char> a;
    unsigned char* p = a.allocate(bytes);
    for (std::size_t i = 0; i < bytes; i += 509) p[i] = static_cast<unsigned char>(i);
    p[bytes - 1] = 7;
    for (std::size_t i = 0; i < bytes - 1; i += 509) ASSERT_EQ(p[i], static_cast<unsigned char>(i)) << bytes;
    EXPECT_EQ(p[bytes - 1], 7);
    a.deallocate(p, bytes);
  }
  std::vector<int> foreign(3 * kBulkHugePageBytes / sizeof(int) + 3);
  for (std::size_t i = 0; i < foreign.size(); ++i) foreign[i] = static_cast<int>(i);
  advise_huge_pages(foreign.data(), foreign.size() * sizeof(int));
  advise_huge_pages(foreign.data(), 100);  // less than a huge page: nothing to advise
  for (std::size_t i = 0; i < foreign.size(); i += 1021) ASSERT_EQ(foreign[i], static_cast<int>(i));
  EXPECT_EQ(foreign.back(), static_cast<int>(foreign.size() - 1));
}

}  // namespace
}  // namespace isocorr
