// The durable record of jobs, as the job layer needs it: a job is committed (request, options,
// mesh references) before its id is returned, its state is updated as it runs, and its result
// is stored when it ends, so a restart after a crash finds every accepted job again. An
// interface: SqliteJobStore (sqlite_job_store.h) is the daemon's; nothing here names a
// database. Implementations are thread-safe (the manager calls them from several threads,
// never under its own lock).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "isocorr/jobs/fair_share.h"
#include "isocorr/jobs/job.h"
#include "isocorr/util/status.h"

namespace isocorr::jobs {

struct StoredJob {
  std::uint64_t order = 0;  // submission order
  JobSnapshot job;          // as last saved (state, timestamps, result or error; its spec)
  // Whose share it counts against (the JobManager's quota key: "client:NAME", "peer:HOST"; ""
  // for a job stored before clients were kept) and its place in the fair order (fair_share.h).
  std::string client;
  FairTag fair;
};

class SharedQueue;

class JobStore {
 public:
  virtual ~JobStore() = default;

  // Inserts or replaces a job (by job.job.id); durable when this returns. kIo when the store refuses.
  virtual Status save(const StoredJob& job) = 0;
  // Forgets a job (one that was saved but then not accepted). kIo when the store refuses.
  virtual Status remove(const std::string& job_id) = 0;
  // Every stored job, in submission order. Entries that do not parse are skipped and named in
  // `skipped` (quarantined: removed from the store after the caller logs them). kIo when the
  // store cannot be read.
  virtual Result<std::vector<StoredJob>> load_all(std::vector<std::string>* skipped) = 0;
  // Forgets finished jobs older than `max_age_seconds` and, oldest first, beyond `max_bytes` of
  // stored results; returns how many were dropped.
  virtual Result<std::size_t> apply_retention(double max_age_seconds, std::uint64_t max_bytes) = 0;
  // This server's identity, the prefix of its job ids: the id kept with the jobs, or on the
  // first call for a new store a random one (random_server_id), kept before it is returned, so
  // the same store keeps its id across restarts and two stores never share one. A store that
  // keeps nothing makes one per process. kIo when the store refuses.
  virtual Result<std::string> server_id() = 0;
  // The lowest submission order no job of this store has had, counting jobs since forgotten by
  // retention (their ids are never given out again). 1 for a new store.
  virtual Result<std::uint64_t> next_order() = 0;
  // false: a store that keeps nothing (tests, benchmarks).
  virtual bool persistent() const = 0;
  // The queue every daemon on the same database shares (PostgresJobStore), or null: the
  // JobManager keeps the queue in memory and uses the store only to survive restarts.
  virtual SharedQueue* shared_queue() { return nullptr; }
};

// What the shared queue counts for metrics: every daemon's queued jobs.
struct SharedQueueCounts {
  std::map<std::int64_t, std::size_t> queued_by_priority;
  std::map<std::string, std::size_t> queued_by_client;
  double oldest_queued_seconds = 0;
  std::size_t queued = 0;
};

// A new job as the shared queue took it.
struct Enqueued {
  std::uint64_t event_cursor = 0;  // the id of its stored queued event (events_after's cursor)
  std::uint32_t position = 0;      // jobs ahead of it
};

// A running job's lease, as renew() found it.
struct LeaseCheck {
  std::vector<std::string> lost;              // held by another worker now (or no longer running)
  std::vector<std::string> cancel_requested;  // a client asked, through any daemon
};

// The queue in the database, shared by every daemon given it: a job is queued by enqueue(),
// taken by one worker with claim() and held by a lease its worker renews; a job whose lease
// lapsed (its daemon died) is claimed again and runs from the start. Events go to the database
// so that any daemon's watchers see them. Thread-safe. Every call is a few round trips; kIo
// when the database refuses (the message names the step, never the URI's password).
class SharedQueue {
 public:
  virtual ~SharedQueue() = default;
  // A fresh submission order, unique over every daemon of the database.
  virtual Result<std::uint64_t> allocate_order() = 0;
  // Commits `job` (state queued) with its fair tags computed from the database (fair_share.h:
  // the priority's virtual time, the client's active jobs; `weight` the client's share), written
  // into job.fair, and its queued event. kResourceExhausted when `queue_size` jobs are queued
  // already or the client has `max_per_client` queued or running. Wakes idle workers everywhere.
  virtual Result<Enqueued> enqueue(StoredJob& job, double weight, std::size_t queue_size,
                                   std::size_t max_per_client) = 0;
  // The next job for `worker` (a name unique to this process): first every running job whose
  // lease has lapsed goes back to the queue, then the first queued job by priority, fair start
  // tag and order (FOR UPDATE SKIP LOCKED) is marked running under a lease of `lease_seconds`.
  // nullopt when nothing waits.
  virtual Result<std::optional<StoredJob>> claim(const std::string& worker, double lease_seconds) = 0;
  // Extends the leases of `worker`'s jobs `job_ids`; says which are lost and which a client
  // asked to cancel.
  virtual Result<LeaseCheck> renew(const std::string& worker, const std::vector<std::string>& job_ids,
                                   double lease_seconds) = 0;
  // Records the end of a job `worker` holds, with its final event. false (and nothing written)
  // when the lease is no longer the worker's: another worker runs the job, and it finishes once.
  virtual Result<bool> finish(const std::string& worker, const StoredJob& job) = 0;
  // Ends a queued job (cancelled before it ran); false when it is not queued any more.
  virtual Result<bool> finish_queued(const StoredJob& job) = 0;
  // A job `worker` holds goes back to the queue (this daemon is shutting down).
  virtual Status release(const std::string& worker, const std::string& job_id) = 0;
  // Marks a running job for cancellation (its worker sees it when it renews); false when it
  // is not running.
  virtual Result<bool> request_cancel(const std::string& job_id) = 0;
  // One job as stored now (its state and times from the queue, not only from its last save);
  // nullopt for an unknown id.
  virtual Result<std::optional<StoredJob>> load(const std::string& job_id) = 0;
  // Newest first, without results; `owner` "" for all; `limit` 0: all.
  virtual Result<std::vector<JobSnapshot>> list(std::size_t limit, const std::string& owner) = 0;
  // Queued jobs ahead of a queued one (0 when it is not queued).
  virtual Result<std::uint32_t> queue_position(const std::string& job_id) = 0;
  virtual Result<SharedQueueCounts> counts() = 0;
  // Stores events of a job this worker runs; returns the cursor of the last one.
  virtual Result<std::uint64_t> append_events(const std::string& job_id, const std::vector<JobEvent>& events) = 0;
  // A job's stored events after `cursor` (0: all), in order, with their cursors; a finished
  // event's job takes `spec`.
  virtual Result<std::vector<std::pair<std::uint64_t, JobEvent>>> events_after(
      const std::string& job_id, std::uint64_t cursor, std::shared_ptr<const JobSpec> spec) = 0;
  // Calls `on_jobs()` when any daemon queued or released a job and `on_events(job_id)` when
  // events of a job were stored, from a thread of the store's own, until stop_notifications().
  // Either may also be called spuriously.
  virtual void start_notifications(std::function<void()> on_jobs,
                                   std::function<void(const std::string&)> on_events) = 0;
  virtual void stop_notifications() = 0;
};

// A fresh server id: "isocorr-" and 12 random hexadecimal digits (48 bits from OpenSSL's
// generator), a DNS label. Two servers drawing ids collide with probability ~2^-48.
std::string random_server_id();

}  // namespace isocorr::jobs
