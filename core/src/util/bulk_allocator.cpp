#include "isocorr/util/bulk_allocator.h"

#include <sys/mman.h>

#include <cstdlib>

namespace isocorr {

void* bulk_allocate(std::size_t bytes) {
  if (bytes < kBulkHugePageThreshold) return ::operator new(bytes);
  // Whole huge pages, so that the block shares none with other data.
  const std::size_t rounded = (bytes + kBulkHugePageBytes - 1) / kBulkHugePageBytes * kBulkHugePageBytes;
  void* p = std::aligned_alloc(kBulkHugePageBytes, rounded);
  if (!p) throw std::bad_alloc();
  madvise(p, rounded, MADV_HUGEPAGE);  // advice only: where it fails, normal pages
  return p;
}

void bulk_deallocate(void* p, std::size_t bytes) noexcept {
  if (bytes < kBulkHugePageThreshold) {
    ::operator delete(p);
    return;
  }
  std::free(p);
}

}  // namespace isocorr
