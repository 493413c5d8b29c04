#include "isocorr/parallel.h"

#include <algorithm>
#include <thread>
#include <vector>

namespace isocorr {

unsigned default_thread_count() { return std::max(1u, std::thread::hardware_concurrency()); }

void parallel_for(std::size_t n, unsigned threads,
                  const std::function<void(std::size_t, std::size_t)>& body) {
  if (threads == 0) threads = default_thread_count();
  const std::size_t t = std::min<std::size_t>(threads, n);
  if (t <= 1) {
    if (n > 0) body(0, n);
    return;
  }
  std::vector<std::jthread> workers;
  workers.reserve(t - 1);
  const std::size_t chunk = (n + t - 1) / t;
  for (std::size_t k = 1; k < t; ++k) {
    const std::size_t b = k * chunk, e = std::min(n, b + chunk);
    if (b < e) workers.emplace_back([&body, b, e] { body(b, e); });
  }
  body(0, std::min(n, chunk));
}

}  // namespace isocorr
