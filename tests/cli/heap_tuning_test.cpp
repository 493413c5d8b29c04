#include "heap_tuning.h"

#include <malloc.h>

#include <cstdlib>
#include <cstring>

#include <gtest/gtest.h>

namespace isocorr::cli {
namespace {

TEST(HeapTuning, AReserveStaysInTheHeapAndServesTheBlocksThatFollow) {
  constexpr std::size_t kReserve = std::size_t{16} << 20;
  reserve_huge_page_heap(kReserve);
  // Freed, the reserve is kept by the heap (not handed back to the system)...
  EXPECT_GE(mallinfo2().fordblks, kReserve);
  // ...and a large block that follows is carved from it, not mapped on its own.
  const std::size_t mapped = mallinfo2().hblkhd;
  void* block = std::malloc(kReserve / 2);
  ASSERT_NE(block, nullptr);
  std::memset(block, 0x5a, kReserve / 2);
  EXPECT_EQ(mallinfo2().hblkhd, mapped);
  std::free(block);
  EXPECT_GE(mallinfo2().fordblks, kReserve);
}

}  // namespace
}  // namespace isocorr::cli
