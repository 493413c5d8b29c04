// One job as the job layer holds it while it lives: its snapshot and event log under its own
// lock, what was asked, and its cancel token; shared (shared_ptr) by the manager's table, its
// worker and its watchers.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "isocorr/jobs/fair_share.h"
#include "isocorr/jobs/job.h"
#include "isocorr/util/progress.h"

namespace isocorr::jobs {

struct JobRecord {
  std::mutex mutex;  // guards snapshot and events; taken after the manager's mutex_ or alone, never before it
  std::condition_variable changed;   // notified under `mutex` when an event is added
  JobSnapshot snapshot;              // state, timestamps, result or error
  std::vector<JobEvent> events;      // increasing sequence (gaps once a finished job is compacted)
  // Set before the record is shared, then read only:
  std::shared_ptr<const JobSpec> spec;  // snapshot.spec: what was asked (mesh ids, never inline bytes)
  std::uint64_t order = 0;           // submission order
  std::string quota_key;             // whose max_jobs_per_client and fair share it counts against
  FairTag fair;                      // its place within its priority (fair_share.h)
  // Thread-safe by themselves:
  CancelToken cancel;
  std::atomic<bool> cancelled_by_client{false};
  std::size_t watchers = 0;          // streams following it (JobWatch); guarded by mutex
  // Called after an event is appended, outside `mutex` (JobWatch::on_event); guarded by mutex.
  std::map<std::uint64_t, std::function<void()>> listeners;
  std::uint64_t next_listener = 1;
  // With a shared queue (job_store.h's SharedQueue), guarded by mutex:
  bool remote = false;                 // not run by this daemon now: state and events come from the database
  std::uint64_t event_cursor = 0;      // the last stored event this record has (read from the database)
  std::uint64_t flushed_sequence = 0;  // this daemon's run: its events up to here are stored
  std::atomic<bool> lease_lost{false};  // another worker holds the job now: this run's end is not recorded
  bool finished() const { return is_finished(snapshot.state); }  // caller holds mutex
};

}  // namespace isocorr::jobs
