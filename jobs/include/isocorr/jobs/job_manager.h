// The daemon's jobs: a bounded priority queue (higher priority first, clients in turn within one:
// fair_share.h), a pool
// of worker threads that run them (never gRPC's threads), each job's event log that watchers
// replay and follow, cancellation and deadlines, per-client quotas and recovery from the job
// store (JobStore). Plain C++ types throughout (job.h): the gRPC service converts at its edge, so
// this layer is tested and reused without any transport. Running one job: job_execution.h; the
// event log and watches: event_log.h.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "isocorr/jobs/event_log.h"
#include "isocorr/jobs/fair_share.h"
#include "isocorr/jobs/job.h"
#include "isocorr/jobs/job_metrics.h"
#include "isocorr/jobs/job_record.h"
#include "isocorr/jobs/job_store.h"
#include "isocorr/jobs/mesh_store.h"
#include "isocorr/jobs/shape_cache.h"
#include "isocorr/matching/match_options.h"

namespace isocorr::jobs {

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
  // Fair-share weights by client (quota key: client_quota_key(NAME), or "peer:HOST"); a client
  // not named here has kDefaultShareWeight. A client of weight 2 is served twice as often as one
  // of weight 1 while both have jobs waiting at the same priority.
  std::map<std::string, double> share_weights;
  JobMetrics* metrics = nullptr;      // counts finished jobs, phase times, generations; null: none
  // false: the workers (and so recovered jobs) wait for start() — the daemon first checks that
  // it can listen, with its TLS files and tokens.
  bool start_workers = true;
  // With a store that has a SharedQueue (PostgreSQL): a running job's lease (renewed every third
  // of it; a daemon that dies loses its jobs to others this long after), how often idle workers
  // and watchers of other daemons' jobs look without a notification, and whether to listen for
  // notifications at all (false: polling only). Measured with `isocorr_bench_service --database
  // URI --watch-elsewhere [--notify off --poll-ms N]` (a job on daemon A, its watcher on B):
  // NOTIFY is the default because polling adds about half the interval to every event (figures in
  // docs/deploy.md); events reach the database every 50 ms either way.
  double lease_seconds = 15;
  std::chrono::milliseconds poll_interval{1000};
  bool notifications = true;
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

  // Checks the job (mesh references, matrices; options were checked by to_job_spec), stores
  // inline meshes, commits the job to the database and queues it. kInvalidArgument or kNotFound
  // for a bad request, kResourceExhausted when the queue is full, kUnavailable after shutdown began,
  // kIo when the database refuses.
  // `owner` is the authenticated client ("" without authentication): jobs and meshes belong to
  // the client that created them, and every lookup by another client is kNotFound.
  // `quota_key` names the client for max_jobs_per_client (client_quota_key(owner), or without
  // authentication the peer's host); "" means client_quota_key(owner). kResourceExhausted past that limit or when the job's
  // memory estimate is above max_job_bytes.
  // `watch` (optional) receives a watch of the job made before it can run, so that none of its
  // events is compacted away (SubmitAndWatch).
  Result<JobSnapshot> submit(JobSpec spec, const std::string& owner = "", const std::string& quota_key = "",
                             std::unique_ptr<JobWatch>* watch = nullptr);

  Result<std::shared_ptr<JobRecord>> find(const std::string& job_id, const std::string& owner = "") const;
  // The job's current state (with its position while queued).
  Result<JobSnapshot> get(const std::string& job_id, const std::string& owner = "") const;
  // Newest first, without results; `limit` 0: all.
  std::vector<JobSnapshot> list(std::size_t limit, const std::string& owner = "") const;
  Result<JobSnapshot> cancel(const std::string& job_id, const std::string& owner = "");

  // A watch of the job; kNotFound when it is unknown to `owner`.
  Result<std::unique_ptr<JobWatch>> watch(const std::string& job_id, const std::string& owner = "") const;

  // Its events: wait_events (event_log.h) on the watch's record.

  // Stops taking jobs, lets running ones finish for up to `grace`, then cancels them and every
  // queued job (each ends CANCELLED with a message). Idempotent.
  void shutdown(std::chrono::milliseconds grace);

  // Waits until no job runs (after shutdown: every job has its final event), at most `timeout`;
  // true when idle.
  bool wait_idle(std::chrono::milliseconds timeout);

  // Starts the workers when the options did not (idempotent).
  void start();

  std::size_t queued() const;
  std::size_t running() const;
  const std::string& server_id() const { return options_.server_id; }
  std::size_t max_samples() const { return options_.max_samples; }
  // Queue depth by priority, running jobs, cache statistics: what a metrics scrape reads.
  LiveCounts live_counts() const;
  std::size_t workers() const;

 private:
  // The first half of submit: mesh references and matrices checked, inline meshes stored (the
  // spec then names them by id), the memory estimate checked when the sizes are known. Returns
  // the sides' descriptions. No lock taken.
  Result<std::pair<std::string, std::string>> validate(JobSpec& spec, const std::string& owner);
  // The second half: queue and quota room taken under mutex_, the job committed to the store
  // outside it, then queued (or its room given back when the store or a shutdown refuses).
  Result<JobSnapshot> admit(JobSpec spec, std::pair<std::string, std::string> descriptions, const std::string& owner,
                            const std::string& quota_key, std::unique_ptr<JobWatch>* watch);
  // A new record's snapshot as queued (its id from record.order, this server's id), its spec
  // shared with the snapshot, its deadline set. Both admissions use it. O(1).
  void start_queued(JobRecord& record, JobSpec spec, const std::pair<std::string, std::string>& descriptions,
                    const std::string& owner) const;
  void worker_loop();
  // Runs a dequeued job (execute_job) and records how it ended.
  void run(const std::shared_ptr<JobRecord>& record);
  // Ends a job; `persist` false leaves the stored record as it was (a shutdown cancels jobs
  // only for this process: they run again after a restart).
  void finish(JobRecord& record, JobState state, const std::optional<Error>& error,
              std::optional<MatchResult> result, bool geodesics_cached = false, bool persist = true);
  void recover(std::vector<std::string>* log);
  // The shared queue (shared_ non-null): admission through the database, a worker that claims
  // jobs there, a claimed job's record, a remote record brought up to date from the database,
  // a local run's events stored, and the thread that renews leases, stores events and follows
  // other daemons' jobs for watchers here.
  Result<JobSnapshot> admit_shared(JobSpec spec, std::pair<std::string, std::string> descriptions,
                                   const std::string& owner, const std::string& quota_key,
                                   std::unique_ptr<JobWatch>* watch);
  void shared_worker_loop();
  void start_following();  // the lease thread and the database's notifications (constructor)
  std::shared_ptr<JobRecord> adopt(StoredJob claimed);
  std::shared_ptr<JobRecord> load_remote(const std::string& job_id) const;
  void sync_remote(const std::shared_ptr<JobRecord>& record) const;
  void flush_events(JobRecord& record);
  void lease_loop();
  bool finish_shared(JobRecord& record, const JobSnapshot& final_state);
  std::uint32_t position_of(const JobRecord& record) const;  // caller holds mutex_
  void forget_old_jobs();                                     // caller holds mutex_

  // Thread-safe by themselves (their own locks); no call into them is made under mutex_:
  // disk I/O (the database, the mesh store) never holds up the queue.
  MeshStore& meshes_;
  ShapeCache& cache_;
  JobStore& store_;
  const JobManagerOptions options_;   // fixed after construction (server_id resolved)
  JobMetrics* metrics_ = nullptr;    // options_.metrics

  // Guards every member below. Lock order: mutex_, then a record's mutex.
  mutable std::mutex mutex_;
  std::condition_variable work_;      // notified under mutex_: a job queued, one ended, stopping
  // Queue order: (-priority, fair start tag, order) -> job.
  using QueueKey = std::tuple<std::int64_t, double, std::uint64_t>;
  static QueueKey queue_key(const JobRecord& record);
  std::map<QueueKey, std::shared_ptr<JobRecord>> queue_;
  FairShare fair_;                    // the virtual times and the active clients' finish tags
  mutable std::map<std::string, std::shared_ptr<JobRecord>> jobs_;  // mutable: remote jobs are looked up on demand
  mutable std::deque<std::string> finished_order_;
  std::set<std::shared_ptr<JobRecord>> running_;
  std::map<std::string, std::size_t> active_per_client_;  // queued + running + being committed, by quota_key
  std::size_t committing_ = 0;        // accepted submissions being written to the database
  std::uint64_t next_order_ = 1;
  bool stopping_ = false;
  std::vector<std::thread> workers_;  // started by start(), joined by the destructor (after stopping_)

  // The shared queue: null without one. worker_id_ names this process's leases.
  SharedQueue* shared_ = nullptr;
  std::string worker_id_;
  std::uint64_t wake_generation_ = 0;  // guarded by mutex_: a job was queued somewhere
  // Guarded by mutex_: remote records not finished (followed for their watchers), job ids with
  // new stored events, and the lease thread's stop.
  mutable std::set<std::shared_ptr<JobRecord>> remote_active_;
  std::set<std::string> events_due_;
  std::condition_variable lease_wake_;
  bool lease_stopping_ = false;
  std::thread lease_thread_;
  // One remote sync, adoption of a claimed job or shared admission at a time (taken before
  // mutex_, never under it).
  mutable std::mutex sync_mutex_;
  std::mutex flush_mutex_;          // one flush at a time
};

}  // namespace isocorr::jobs
