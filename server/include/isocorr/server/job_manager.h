// The daemon's jobs: a bounded priority queue (higher priority first, FIFO within one), a pool
// of worker threads that run them (never gRPC's threads), each job's event log that watchers
// replay and follow, cancellation and deadlines. Independent of gRPC transport; it speaks the
// service's messages.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "isocorr/matching/correspondence.h"
#include "isocorr/util/progress.h"
#include "isocorr/v1/correspondence.pb.h"
#include "isocorr/server/job_store.h"
#include "isocorr/server/mesh_store.h"
#include "isocorr/server/server_metrics.h"
#include "isocorr/server/shape_cache.h"

namespace isocorr::server {

namespace v1 = ::isocorr::v1;

struct JobManagerOptions {
  unsigned workers = 0;           // 0: one per core
  std::size_t queue_size = 256;   // queued jobs at most (running ones not counted)
  std::size_t max_samples = 1000;
  std::size_t max_jobs_kept = 10000;  // finished jobs beyond this are forgotten, oldest first
  std::size_t max_jobs_per_client = 64;  // queued + running jobs of one client at most
  // A job whose estimate_match_bytes is above this is refused (at submission when the mesh
  // sizes are known, else before it prepares anything).
  std::size_t max_job_bytes = std::size_t{4} << 30;
  // Prefix of job ids, unique among the servers a client uses; "": the store's own id
  // (JobStore::server_id: random at first start, then kept with the jobs).
  std::string server_id;
  ServerMetrics* metrics = nullptr;   // counts finished jobs, phase times, generations; null: none
};

// One job and everything watchers need; guarded by `mutex`.
struct JobRecord {
  std::mutex mutex;
  std::condition_variable changed;
  v1::Job job;                       // state, options, timestamps, result or error
  v1::SubmitJobRequest request;
  std::vector<v1::JobEvent> events;  // sequence 1, 2, ... (index + 1)
  CancelToken cancel;
  std::atomic<bool> cancelled_by_client{false};
  std::uint64_t order = 0;           // submission order
  std::string quota_key;             // whose max_jobs_per_client it counts against
  bool finished() const {
    return job.state() == v1::JOB_STATE_SUCCEEDED || job.state() == v1::JOB_STATE_FAILED ||
           job.state() == v1::JOB_STATE_CANCELLED;
  }
};

// The per-client limit's key of an authenticated client ("" for no owner).
inline std::string client_quota_key(const std::string& owner) { return owner.empty() ? "" : "client:" + owner; }

class JobManager {
 public:
  // Jobs found in `store` are taken up again first: finished ones stay retrievable, queued and
  // running ones are queued again in their order and priority (running ones start from
  // scratch: same seed, same result). `recovered_log` receives one line per skipped entry.
  JobManager(MeshStore& meshes, ShapeCache& cache, JobStore& store, JobManagerOptions options,
             std::vector<std::string>* recovered_log = nullptr);
  ~JobManager();
  JobManager(const JobManager&) = delete;
  JobManager& operator=(const JobManager&) = delete;

  // Checks the request (options, mesh references, matrices) and queues it. kInvalidArgument or
  // kNotFound for a bad request, kResourceExhausted when the queue is full, kCancelled after
  // shutdown began.
  // `owner` is the authenticated client ("" without authentication): jobs and meshes belong to
  // the client that created them, and every lookup by another client is kNotFound.
  // `quota_key` names the client for max_jobs_per_client (client_quota_key(owner), or without
  // authentication the peer's host); "" means client_quota_key(owner). kResourceExhausted past that limit or when the job's
  // memory estimate is above max_job_bytes.
  Result<v1::Job> submit(const v1::SubmitJobRequest& request, const std::string& owner = "",
                         const std::string& quota_key = "");

  Result<std::shared_ptr<JobRecord>> find(const std::string& job_id, const std::string& owner = "") const;
  // The job's current state (with its position while queued).
  Result<v1::Job> get(const std::string& job_id, const std::string& owner = "") const;
  std::vector<v1::Job> list(std::size_t limit, const std::string& owner = "") const;
  Result<v1::Job> cancel(const std::string& job_id, const std::string& owner = "");

  // Waits until the job has events from `next_sequence` on, or has finished, or `until`
  // passes; appends them to `out`. Returns true while more events may come.
  bool wait_events(JobRecord& record, std::uint64_t next_sequence, std::vector<v1::JobEvent>& out,
                   std::chrono::steady_clock::time_point until) const;

  // Stops taking jobs, lets running ones finish for up to `grace`, then cancels them and every
  // queued job (each ends CANCELLED with a message). Idempotent.
  void shutdown(std::chrono::milliseconds grace);

  std::size_t queued() const;
  std::size_t running() const;
  const std::string& server_id() const { return options_.server_id; }
  // Queue depth by priority, running jobs, cache statistics: what a metrics scrape reads.
  LiveCounts live_counts() const;
  std::size_t workers() const { return workers_.size(); }

 private:
  void worker_loop();
  void run(const std::shared_ptr<JobRecord>& record);
  // Ends a job; `persist` false leaves the stored record as it was (a shutdown cancels jobs
  // only for this process: they run again after a restart).
  void finish(JobRecord& record, v1::JobState state, const std::optional<Error>& error,
              const v1::JobResult* result, bool persist = true);
  void recover(std::vector<std::string>* log);
  std::uint32_t position_of(const JobRecord& record) const;  // caller holds mutex_
  void forget_old_jobs();                                     // caller holds mutex_
  // kResourceExhausted naming the estimate and the limit when a job would need too much.
  Status check_memory(const MatchOptions& options, std::size_t source_vertices, std::size_t target_vertices) const;

  MeshStore& meshes_;
  ShapeCache& cache_;
  JobStore& store_;
  JobManagerOptions options_;
  mutable std::mutex mutex_;
  std::condition_variable work_;
  // Queue order: (-priority, order) -> job.
  std::map<std::pair<std::int64_t, std::uint64_t>, std::shared_ptr<JobRecord>> queue_;
  std::map<std::string, std::shared_ptr<JobRecord>> jobs_;
  std::deque<std::string> finished_order_;
  std::set<std::shared_ptr<JobRecord>> running_;
  std::map<std::string, std::size_t> active_per_client_;  // queued + running, by quota_key
  std::uint64_t next_order_ = 1;
  bool stopping_ = false;
  std::vector<std::thread> workers_;
  ServerMetrics* metrics_ = nullptr;  // options_.metrics
};

}  // namespace isocorr::server
