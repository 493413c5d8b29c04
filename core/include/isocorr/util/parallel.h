// Splitting loops over threads. Work items must not depend on which thread runs them, so the
// results are the same for every thread count.
#pragma once

#include <cstddef>
#include <functional>

namespace isocorr {

// Threads to use when the caller says 0: one per hardware thread (at least 1).
unsigned default_thread_count();

// Calls body(begin, end) on disjoint contiguous chunks covering [0, n) — chunk k is
// [k c, (k + 1) c) with c = ceil(n / t), t = min(threads, n) — using up to `threads` threads
// (the calling thread included; 0 = default_thread_count()). Returns when all are done. The
// other threads are a process-wide pool started on first use and kept (no thread is started
// per call); nested calls are safe (a waiting thread runs queued chunks). Those chunks may be any
// caller's: a body must not hold per-thread scratch (thread_local) across a parallel_for call of
// its own, or a chunk run meanwhile on the same thread may use it too. If bodies throw, the
// first exception is rethrown here after every chunk has finished.
void parallel_for(std::size_t n, unsigned threads,
                  const std::function<void(std::size_t, std::size_t)>& body);

// Calls body(begin, end) on the blocks [k g, min(n, (k + 1) g)) covering [0, n) (g = grain, 0
// taken as 1), each claimed, in ascending k, by whichever of up to `threads` threads (the calling
// thread included; 0 = default_thread_count()) is free next: for items of uneven cost, where
// parallel_for's fixed chunks leave one thread waiting for the other. Which thread runs a block
// is not fixed, so a body must not depend on it. Returns when all are done; exceptions as
// parallel_for. O(n / g) claims.
void parallel_for_dynamic(std::size_t n, unsigned threads, std::size_t grain,
                          const std::function<void(std::size_t, std::size_t)>& body);

// Threads the pool has started so far (for tests and diagnostics). O(1).
std::size_t parallel_pool_threads();

}  // namespace isocorr
