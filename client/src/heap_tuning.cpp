#include "heap_tuning.h"

#include <malloc.h>

#include <algorithm>
#include <cstdlib>

#include "isocorr/util/bulk_allocator.h"

namespace isocorr::cli {

namespace {
constexpr std::size_t kMmapThreshold = std::size_t{32} << 20;
constexpr std::size_t kTrimThreshold = std::size_t{8} << 20;
}  // namespace

void tune_heap_for_short_process() {
  mallopt(M_MMAP_THRESHOLD, static_cast<int>(kMmapThreshold));
  mallopt(M_TRIM_THRESHOLD, static_cast<int>(kTrimThreshold));
}

void reserve_huge_page_heap(std::size_t bytes) {
  // Below the mmap threshold, so that the block comes from the heap's top; freed, it merges
  // back into the top, which the raised trim threshold keeps.
  bytes = std::min(bytes, kMmapThreshold - (std::size_t{2} << 20));
  if (bytes == 0) return;
  mallopt(M_MMAP_THRESHOLD, static_cast<int>(kMmapThreshold));
  mallopt(M_ARENA_MAX, 1);
  mallopt(M_TRIM_THRESHOLD, static_cast<int>(bytes + kTrimThreshold));
  void* block = std::malloc(bytes);
  if (!block) return;
  advise_huge_pages(block, bytes);
  std::free(block);
}

}  // namespace isocorr::cli
