// Splitting loops over threads. Work items must not depend on which thread runs them, so the
// results are the same for every thread count.
#pragma once

#include <cstddef>
#include <functional>

namespace isocorr {

// Threads to use when the caller says 0: one per hardware thread (at least 1).
unsigned default_thread_count();

// Calls body(begin, end) on disjoint contiguous chunks covering [0, n), using up to `threads`
// threads (the calling thread included; 0 = default_thread_count()). Returns when all are done.
void parallel_for(std::size_t n, unsigned threads,
                  const std::function<void(std::size_t, std::size_t)>& body);

}  // namespace isocorr
