// parallel_for: every index once, in the documented chunks, on a pool that does not grow per
// call; nested calls finish, and a caller waiting for its chunks runs those a nested call
// queued; a body's exception reaches the caller instead of terminating.
// parallel_for_dynamic: every index once, in the documented blocks, however uneven the work.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <utility>
#include <vector>

#include "isocorr/util/parallel.h"

namespace isocorr {
namespace {

TEST(ParallelFor, CoversEveryIndexOnceInTheDocumentedChunks) {
  for (const std::size_t n : {0u, 1u, 2u, 5u, 7u, 100u, 1001u}) {
    for (const unsigned threads : {1u, 2u, 3u, 8u}) {
      std::vector<std::atomic<int>> hits(n);
      std::mutex m;
      std::set<std::pair<std::size_t, std::size_t>> chunks;
      parallel_for(n, threads, [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) ++hits[i];
        const std::lock_guard<std::mutex> lock(m);
        chunks.emplace(b, e);
      });
      for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(hits[i].load(), 1) << "n " << n << " threads " << threads;
      const std::size_t t = std::min<std::size_t>(threads, n);
      std::set<std::pair<std::size_t, std::size_t>> expected;
      if (t == 1) expected.emplace(0, n);
      if (t > 1) {
        const std::size_t c = (n + t - 1) / t;
        for (std::size_t b = 0; b < n; b += c) expected.emplace(b, std::min(n, b + c));
      }
      EXPECT_EQ(chunks, expected) << "n " << n << " threads " << threads;
    }
  }
}

TEST(ParallelForDynamic, CoversEveryIndexOnceInBlocksOfTheGrain) {
  for (const std::size_t n : {0u, 1u, 5u, 100u, 999u}) {
    for (const unsigned threads : {1u, 2u, 3u}) {
      for (const std::size_t grain : {0u, 1u, 7u, 64u, 5000u}) {
        std::vector<std::atomic<int>> hits(n);
        std::mutex m;
        std::set<std::pair<std::size_t, std::size_t>> blocks;
        parallel_for_dynamic(n, threads, grain, [&](std::size_t b, std::size_t e) {
          // Uneven work: the low indices cost far more than the high ones.
          volatile double sink = 0;
          for (std::size_t k = 0; k < (n - b) * 50; ++k) sink = sink + 1.0;
          for (std::size_t i = b; i < e; ++i) ++hits[i];
          const std::lock_guard<std::mutex> lock(m);
          blocks.emplace(b, e);
        });
        for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(hits[i].load(), 1) << "n " << n << " grain " << grain;
        const std::size_t g = std::max<std::size_t>(1, grain);
        std::set<std::pair<std::size_t, std::size_t>> expected;
        for (std::size_t b = 0; b < n; b += g) expected.emplace(b, std::min(n, b + g));
        EXPECT_EQ(blocks, expected) << "n " << n << " threads " << threads << " grain " << grain;
      }
    }
  }
}

TEST(ParallelFor, ThePoolDoesNotGrowPerCall) {
  parallel_for(4, 3, [](std::size_t, std::size_t) {});
  const std::size_t started = parallel_pool_threads();
  EXPECT_GE(started, 2u);
  for (int k = 0; k < 200; ++k) parallel_for(4, 3, [](std::size_t, std::size_t) {});
  EXPECT_EQ(parallel_pool_threads(), started);
}

TEST(ParallelFor, NestedCallsFinish) {
  std::atomic<int> total{0};
  parallel_for(4, 4, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      parallel_for(10, 4, [&](std::size_t bb, std::size_t ee) { total += static_cast<int>(ee - bb); });
    }
  });
  EXPECT_EQ(total.load(), 40);
}

TEST(ParallelFor, ACallerWaitingForItsChunksRunsThoseANestedCallQueued) {
  // The outer call's first chunk holds its thread until the second has started elsewhere, then
  // returns: its caller waits while the worker runs the second chunk, which starts a nested
  // call whose first chunk waits for its second to start. In a fresh pool (ctest runs each test
  // in a process of its own) the worker is the only other thread, so only the waiting caller
  // can start that second chunk; sleeping instead, it would leave it queued until the first
  // gave up.
  using namespace std::chrono_literals;
  const auto wait_for = [](const std::atomic<bool>& flag) {
    const auto deadline = std::chrono::steady_clock::now() + 5s;
    while (!flag.load() && std::chrono::steady_clock::now() < deadline) std::this_thread::yield();
    return flag.load();
  };
  std::atomic<bool> outer_second_started{false}, nested_second_started{false}, started_in_time{false};
  parallel_for(2, 2, [&](std::size_t b, std::size_t) {
    if (b == 0) {
      wait_for(outer_second_started);
      return;
    }
    outer_second_started = true;
    std::this_thread::sleep_for(50ms);  // the caller is waiting by now
    parallel_for(2, 2, [&](std::size_t nb, std::size_t) {
      if (nb == 1) {
        nested_second_started = true;
        return;
      }
      started_in_time = wait_for(nested_second_started);
    });
  });
  EXPECT_TRUE(started_in_time);
}

TEST(ParallelFor, ABodysExceptionReachesTheCallerAfterEveryChunk) {
  std::atomic<int> finished{0};
  EXPECT_THROW(parallel_for(8, 4,
                            [&](std::size_t b, std::size_t) {
                              if (b == 2) throw std::runtime_error("chunk failed");
                              ++finished;
                            }),
               std::runtime_error);
  EXPECT_EQ(finished.load(), 3);
  // The pool still works afterwards.
  std::atomic<int> after{0};
  parallel_for(8, 4, [&](std::size_t b, std::size_t e) { after += static_cast<int>(e - b); });
  EXPECT_EQ(after.load(), 8);
}

}  // namespace
}  // namespace isocorr
