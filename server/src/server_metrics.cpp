#include "isocorr/server/server_metrics.h"

#include <grpcpp/support/status_code_enum.h>

#include <exception>

namespace isocorr::server {

// What the exposer collects: the registry, refreshed first from the live counts.
class ServerMetrics::Scrape final : public prometheus::Collectable {
 public:
  explicit Scrape(ServerMetrics& owner) : owner_(owner) {}
  std::vector<prometheus::MetricFamily> Collect() const override {
    owner_.refresh();
    return owner_.registry_->Collect();
  }

 private:
  ServerMetrics& owner_;
};

namespace {

const char* code_name(int code) {
  switch (static_cast<grpc::StatusCode>(code)) {
    case grpc::StatusCode::CANCELLED: return "CANCELLED";
    case grpc::StatusCode::INVALID_ARGUMENT: return "INVALID_ARGUMENT";
    case grpc::StatusCode::DEADLINE_EXCEEDED: return "DEADLINE_EXCEEDED";
    case grpc::StatusCode::NOT_FOUND: return "NOT_FOUND";
    case grpc::StatusCode::PERMISSION_DENIED: return "PERMISSION_DENIED";
    case grpc::StatusCode::RESOURCE_EXHAUSTED: return "RESOURCE_EXHAUSTED";
    case grpc::StatusCode::FAILED_PRECONDITION: return "FAILED_PRECONDITION";
    case grpc::StatusCode::UNAVAILABLE: return "UNAVAILABLE";
    case grpc::StatusCode::UNAUTHENTICATED: return "UNAUTHENTICATED";
    case grpc::StatusCode::INTERNAL: return "INTERNAL";
    default: return "OTHER";
  }
}

}  // namespace

ServerMetrics::ServerMetrics()
    : registry_(std::make_shared<prometheus::Registry>()),
      queue_depth_(prometheus::BuildGauge().Name("isocorr_queue_depth").Help("Jobs waiting, by priority").Register(*registry_)),
      running_(prometheus::BuildGauge().Name("isocorr_running_jobs").Help("Jobs running now").Register(*registry_).Add({})),
      finished_(prometheus::BuildCounter()
                    .Name("isocorr_jobs_finished_total")
                    .Help("Jobs that ended, by final state")
                    .Register(*registry_)),
      phase_seconds_(prometheus::BuildHistogram()
                         .Name("isocorr_phase_seconds")
                         .Help("Wall time of each phase of a job (cached geodesics not counted)")
                         .Register(*registry_)),
      generations_(prometheus::BuildCounter()
                       .Name("isocorr_ga_generations_total")
                       .Help("GA generations run (rate(): generations per second)")
                       .Register(*registry_)
                       .Add({})),
      rejected_(prometheus::BuildCounter()
                    .Name("isocorr_rejected_requests_total")
                    .Help("Calls answered with an error, by gRPC status code")
                    .Register(*registry_)),
      upload_bytes_(prometheus::BuildCounter()
                        .Name("isocorr_upload_bytes_total")
                        .Help("Mesh bytes received by UploadMesh")
                        .Register(*registry_)
                        .Add({})),
      cache_hits_(prometheus::BuildCounter()
                      .Name("isocorr_cache_hits_total")
                      .Help("Prepared shapes found in the cache")
                      .Register(*registry_)
                      .Add({})),
      cache_misses_(prometheus::BuildCounter()
                        .Name("isocorr_cache_misses_total")
                        .Help("Prepared shapes computed because the cache lacked them")
                        .Register(*registry_)
                        .Add({})),
      cache_bytes_(prometheus::BuildGauge()
                       .Name("isocorr_cache_bytes")
                       .Help("Memory held by cached prepared shapes")
                       .Register(*registry_)
                       .Add({})),
      cache_entries_(prometheus::BuildGauge()
                         .Name("isocorr_cache_entries")
                         .Help("Prepared shapes in the cache")
                         .Register(*registry_)
                         .Add({})),
      client_queue_depth_(prometheus::BuildGauge()
                              .Name("isocorr_client_queue_depth")
                              .Help("Jobs waiting, by client (client:TOKEN_NAME, or peer:HOST without tokens)")
                              .Register(*registry_)),
      oldest_queued_(prometheus::BuildGauge()
                         .Name("isocorr_oldest_queued_seconds")
                         .Help("Age of the job that has waited longest (0: none waits)")
                         .Register(*registry_)
                         .Add({})) {
  for (const char* state : {"succeeded", "failed", "cancelled"}) finished_.Add({{"state", state}});
  queue_gauges_[0] = &queue_depth_.Add({{"priority", "0"}});  // the default priority, listed from the start
  scrape_ = std::make_shared<Scrape>(*this);
}

ServerMetrics::~ServerMetrics() { exposer_.reset(); }  // no scrape after the members go

Status ServerMetrics::serve(const std::string& listen, std::function<LiveCounts()> live) {
  live_ = std::move(live);
  try {
    exposer_ = std::make_unique<prometheus::Exposer>(listen, 1);
  } catch (const std::exception& e) {
    return Error{ErrorCode::kIo, "cannot serve metrics on " + listen + ": " + e.what()};
  }
  exposer_->RegisterCollectable(scrape_);
  return Ok{};
}

void ServerMetrics::stop() { exposer_.reset(); }

int ServerMetrics::port() const {
  if (!exposer_) return 0;
  const auto ports = exposer_->GetListeningPorts();
  return ports.empty() ? 0 : ports.front();
}

void ServerMetrics::refresh() {
  if (!live_) return;
  const LiveCounts now = live_();
  const std::lock_guard<std::mutex> lock(refresh_mutex_);
  for (auto& [priority, gauge] : queue_gauges_) gauge->Set(0);  // priorities no job waits at
  for (const auto& [priority, count] : now.queued_by_priority) {
    auto& gauge = queue_gauges_[priority];
    if (!gauge) gauge = &queue_depth_.Add({{"priority", std::to_string(priority)}});
    gauge->Set(static_cast<double>(count));
  }
  for (auto& [client, gauge] : client_gauges_) gauge->Set(0);  // clients with nothing waiting now
  for (const auto& [client, count] : now.queued_by_client) {
    auto& gauge = client_gauges_[client];
    if (!gauge) gauge = &client_queue_depth_.Add({{"client", client}});
    gauge->Set(static_cast<double>(count));
  }
  oldest_queued_.Set(now.oldest_queued_seconds);
  running_.Set(static_cast<double>(now.running));
  // The cache counts since start; the counters move by what changed since the last scrape.
  if (now.cache.hits > last_cache_.hits) cache_hits_.Increment(static_cast<double>(now.cache.hits - last_cache_.hits));
  if (now.cache.misses > last_cache_.misses) {
    cache_misses_.Increment(static_cast<double>(now.cache.misses - last_cache_.misses));
  }
  cache_bytes_.Set(static_cast<double>(now.cache.bytes));
  cache_entries_.Set(static_cast<double>(now.cache.entries));
  last_cache_ = now.cache;
}

void ServerMetrics::job_finished(const std::string& state) { finished_.Add({{"state", state}}).Increment(); }

void ServerMetrics::phase_finished(Phase phase, double seconds) {
  static const prometheus::Histogram::BucketBoundaries kBuckets = {0.01, 0.03, 0.1, 0.3, 1, 3, 10, 30, 100, 300};
  phase_seconds_.Add({{"phase", phase_name(phase)}}, kBuckets).Observe(seconds);
}

void ServerMetrics::generation() { generations_.Increment(); }

void ServerMetrics::rejected(int grpc_code) { rejected_.Add({{"code", code_name(grpc_code)}}).Increment(); }

void ServerMetrics::uploaded(std::size_t bytes) { upload_bytes_.Increment(static_cast<double>(bytes)); }

}  // namespace isocorr::server
