#include "isocorr/util/bulk_allocator.h"

#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <new>

namespace isocorr {

namespace {

// The block's length in whole pages of the system's size.
std::size_t mapped_bytes(std::size_t bytes) {
  static const auto page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
  return (bytes + page - 1) / page * page;
}

}  // namespace

void advise_huge_pages(void* p, std::size_t bytes) noexcept {
  const auto begin = reinterpret_cast<std::uintptr_t>(p);
  const std::uintptr_t first = (begin + kBulkHugePageBytes - 1) / kBulkHugePageBytes * kBulkHugePageBytes;
  const std::uintptr_t last = (begin + bytes) / kBulkHugePageBytes * kBulkHugePageBytes;
  if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
}

void* bulk_allocate(std::size_t bytes) {
  if (bytes < kBulkHugePageThreshold) return ::operator new(bytes);
  // Map a huge page more than needed, keep the part that starts on a huge-page boundary.
  const std::size_t size = mapped_bytes(bytes);
  const std::size_t span = size + kBulkHugePageBytes;
  void* raw = mmap(nullptr, span, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (raw == MAP_FAILED) throw std::bad_alloc();
  const auto base = reinterpret_cast<std::uintptr_t>(raw);
  const std::uintptr_t start = (base + kBulkHugePageBytes - 1) / kBulkHugePageBytes * kBulkHugePageBytes;
  if (start > base) munmap(raw, start - base);
  if (base + span > start + size) munmap(reinterpret_cast<void*>(start + size), base + span - (start + size));
  void* p = reinterpret_cast<void*>(start);
  advise_huge_pages(p, bytes);
  return p;
}

void bulk_deallocate(void* p, std::size_t bytes) noexcept {
  if (bytes < kBulkHugePageThreshold) {
    ::operator delete(p);
    return;
  }
  munmap(p, mapped_bytes(bytes));
}

}  // namespace isocorr
