// An allocator for the large numeric arrays (geodesic rows, factor entries, solve work vectors)
// that the distance runs overwrite anyway.
#pragma once

#include <cstddef>
#include <memory>
#include <new>
#include <utility>

namespace isocorr {

// Blocks of at least kBulkHugePageThreshold bytes are mappings of their own that start on a
// 2 MiB boundary, their whole 2 MiB pages marked for transparent huge pages (madvise
// MADV_HUGEPAGE; a no-op where the kernel has them off) and the rest of the block on normal
// pages: a 21 MB row set costs about ten page faults instead of five thousand (a 5 MB one,
// SCAPE's N rows, about 260 instead of 1 250), and no block holds more memory
// than it uses. Smaller blocks come from operator new. Value initialisation (vector::resize)
// leaves the memory as it is: what is read must have been written. Throws std::bad_alloc like
// std::allocator.
void* bulk_allocate(std::size_t bytes);
void bulk_deallocate(void* p, std::size_t bytes) noexcept;
inline constexpr std::size_t kBulkHugePageBytes = std::size_t{2} << 20;
inline constexpr std::size_t kBulkHugePageThreshold = std::size_t{2} << 20;

// Marks the whole 2 MiB pages inside [p, p + bytes) for transparent huge pages, for a large
// block allocated elsewhere and not written yet (e.g. a library's factor storage): advice
// only, nothing is moved or resized, and memory outside whole pages is left alone. O(1).
void advise_huge_pages(void* p, std::size_t bytes) noexcept;

template <class T>
struct BulkAllocator {
  using value_type = T;
  BulkAllocator() = default;
  template <class U>
  BulkAllocator(const BulkAllocator<U>&) noexcept {}
  T* allocate(std::size_t n) {
    if (n > static_cast<std::size_t>(-1) / sizeof(T)) throw std::bad_array_new_length();
    return static_cast<T*>(bulk_allocate(n * sizeof(T)));
  }
  void deallocate(T* p, std::size_t n) noexcept { bulk_deallocate(p, n * sizeof(T)); }
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
  template <class U>
  bool operator==(const BulkAllocator<U>&) const noexcept {
    return true;
  }
};

}  // namespace isocorr
