// A job's event log: appending (which wakes its watchers), compacting a finished job's log, and
// following it (JobWatch, wait_events). A finished job nobody watches keeps its events but the
// per-generation and per-sweep ones (the last of each run of them stays), so that 10 000 kept
// jobs do not hold millions of events.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "isocorr/jobs/job_record.h"

namespace isocorr::jobs {

// Seconds since the epoch, now: the time of events and of a job's steps.
double unix_now();

// Appends an event (the next sequence, stamped `time_unix`, or now when it is 0) to the job's
// log and wakes its waiting watchers. Caller holds record.mutex; it calls the returned listeners
// (call_all) once it has let go of it. O(listeners).
[[nodiscard]] std::vector<std::function<void()>> append_locked(JobRecord& record, JobEventBody body,
                                                               double time_unix = 0);
// Appends under the job's lock, then calls the listeners outside it.
void append(JobRecord& record, JobEventBody body);
void call_all(const std::vector<std::function<void()>>& wake);

// Drops the per-generation and per-sweep events of a finished job but the last of each run of
// them: the phases, the choice of phi and the final job stay. Caller holds record.mutex. O(events).
void compact_locked(JobRecord& record);

// Waits until the job has events with sequence >= `next_sequence`, or has finished, or `until`
// passes; appends them to `out`. Returns true while more events may come. Takes record.mutex.
bool wait_events(JobRecord& record, std::uint64_t next_sequence, std::vector<JobEvent>& out,
                 std::chrono::steady_clock::time_point until);

// A watch of a job: while one lasts, the job's full event log is kept (a finished job's log is
// compacted when its last watcher goes).
class JobWatch {
 public:
  explicit JobWatch(std::shared_ptr<JobRecord> record);
  ~JobWatch();
  JobWatch(const JobWatch&) = delete;
  JobWatch& operator=(const JobWatch&) = delete;
  JobRecord& record() const { return *record_; }
  // `wake` is called (from the thread that added it, without the job's lock held) after every
  // event appended to the job's log from now on, until this watch goes. It must be quick: it
  // runs on the job's worker thread. At most one per watch.
  void on_event(std::function<void()> wake);

 private:
  std::shared_ptr<JobRecord> record_;
  std::uint64_t listener_ = 0;
};

}  // namespace isocorr::jobs
