// How the CLI's own process sets up glibc's malloc: a short-lived process that allocates,
// writes once and frees blocks of up to tens of megabytes all the time (mesh parsing,
// clustering, factorisations, rows), where every fresh 4 KiB page costs a fault (~10 us on a
// VM). What each setting buys and costs is measured in docs/algorithm.md (Speed). The daemon
// keeps glibc's defaults.
#pragma once

#include <cstddef>

namespace isocorr::cli {

// Blocks below 32 MiB come from the heap and are reused there instead of being mapped afresh
// and faulted in page by page; the heap's top is handed back beyond 8 MiB. Call first thing.
void tune_heap_for_short_process();

// For a whole match (every thread allocating: peaks of 35 MiB to hundreds): all threads share
// one malloc arena, whose first `bytes` (at most 30 MiB) are marked for transparent huge pages
// and kept (the top is handed back beyond bytes + 8 MiB; blocks below 32 MiB come from the
// heap, as above), so that the blocks carved from them fault in 2 MiB at a time. Must run
// before a second thread allocates. Changes no result; a no-op where the kernel has
// transparent huge pages off or the heap cannot grow. O(1): nothing is touched.
void reserve_huge_page_heap(std::size_t bytes);

// The reserve every match takes, landmarks too (docs/algorithm.md, Speed: the peaks of the
// benchmark pairs do not grow with it; since a large mesh's landmarks report it without its edge
// graph, theirs fall with it, the 200K scan's 75 -> 62 MiB, and the scan's landmarks take 0.05 s
// less, its file's read and copy faulting in 2 MiB pages).
inline constexpr std::size_t kMatchHugePageHeapBytes = std::size_t{30} << 20;

}  // namespace isocorr::cli
