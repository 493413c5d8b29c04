// The daemon's Prometheus metrics (prometheus-cpp), served over HTTP at /metrics on their own
// port. Counters and histograms are updated as things happen; queue depth, running jobs and
// the cache are read from their owners at each scrape.
#pragma once

#include <prometheus/counter.h>
#include <prometheus/exposer.h>
#include <prometheus/family.h>
#include <prometheus/gauge.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "isocorr/jobs/job_metrics.h"
#include "isocorr/util/progress.h"
#include "isocorr/util/status.h"

namespace isocorr::server {

using jobs::CacheStats;
using jobs::LiveCounts;

// The job layer's counts (JobMetrics) and the service's own (rejected calls, uploads).
class ServerMetrics final : public jobs::JobMetrics {
 public:
  ServerMetrics();
  ~ServerMetrics() override;
  ServerMetrics(const ServerMetrics&) = delete;
  ServerMetrics& operator=(const ServerMetrics&) = delete;

  // Serves /metrics on `listen` (HOST:PORT; port 0 picks a free one). kIo naming the address
  // when it cannot bind. `live` is called at each scrape (from the HTTP server's threads).
  Status serve(const std::string& listen, std::function<LiveCounts()> live);
  int port() const;  // the bound port, 0 before serve()
  void stop();       // stops serving (no scrape reads the daemon's parts after it returns)

  void job_finished(const std::string& state) override;
  void phase_finished(Phase phase, double seconds) override;
  void generation() override;
  void rejected(int grpc_code);  // a call answered with this non-OK status code
  void uploaded(std::size_t bytes);

 private:
  class Scrape;
  void refresh();
  std::shared_ptr<prometheus::Registry> registry_;
  std::shared_ptr<Scrape> scrape_;
  std::unique_ptr<prometheus::Exposer> exposer_;
  std::function<LiveCounts()> live_;
  std::mutex refresh_mutex_;
  prometheus::Family<prometheus::Gauge>& queue_depth_;
  prometheus::Gauge& running_;
  prometheus::Family<prometheus::Counter>& finished_;
  prometheus::Family<prometheus::Histogram>& phase_seconds_;
  prometheus::Counter& generations_;
  prometheus::Family<prometheus::Counter>& rejected_;
  prometheus::Counter& upload_bytes_;
  prometheus::Counter& cache_hits_;
  prometheus::Counter& cache_misses_;
  prometheus::Gauge& cache_bytes_;
  prometheus::Gauge& cache_entries_;
  std::map<std::int64_t, prometheus::Gauge*> queue_gauges_;
  prometheus::Family<prometheus::Gauge>& client_queue_depth_;
  std::map<std::string, prometheus::Gauge*> client_gauges_;
  prometheus::Gauge& oldest_queued_;
  CacheStats last_cache_;
};

}  // namespace isocorr::server
