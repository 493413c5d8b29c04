// What the job layer reports to whoever counts (the daemon's Prometheus metrics, server/): an
// interface, so that the job layer needs no metrics library; and what a scrape reads back.
#pragma once

#include <cstdint>
#include <map>
#include <string>

#include "isocorr/jobs/shape_cache.h"
#include "isocorr/util/progress.h"

namespace isocorr::jobs {

// Called from the jobs' worker threads: implementations are thread-safe and quick.
class JobMetrics {
 public:
  virtual ~JobMetrics() = default;
  // A job ended in `state` ("succeeded", "failed", "cancelled").
  virtual void job_finished(const std::string& state) = 0;
  // A phase of a job took `seconds` (cached geodesics are not reported).
  virtual void phase_finished(Phase phase, double seconds) = 0;
  virtual void generation() = 0;  // one generation of the GA over all samples
};

// The job layer's state now: queue depth by priority and by client, the oldest queued job's age,
// running jobs, cache statistics.
struct LiveCounts {
  std::map<std::int64_t, std::size_t> queued_by_priority;
  std::map<std::string, std::size_t> queued_by_client;  // by quota key ("client:NAME", "peer:HOST")
  double oldest_queued_seconds = 0;                     // 0: nothing queued
  std::size_t running = 0;
  CacheStats cache;
};

}  // namespace isocorr::jobs
