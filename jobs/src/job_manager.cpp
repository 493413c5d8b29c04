#include "isocorr/jobs/job_manager.h"

#include <algorithm>
#include <chrono>
#include <cstdio>

#include <spdlog/spdlog.h>

#include "isocorr/jobs/job_execution.h"
#include "isocorr/matching/correspondence.h"
#include "isocorr/util/parallel.h"

namespace isocorr::jobs {
namespace {

using Clock = std::chrono::steady_clock;

JobManagerOptions with_server_id(JobManagerOptions options, JobStore& store) {
  if (options.server_id.empty()) {
    auto stored = store.server_id();
    options.server_id = stored ? *stored : random_server_id();
  }
  return options;
}

// A deadline in the steady clock, saturated far beyond any job (seconds may be huge).
Clock::time_point deadline_after(double seconds) {
  constexpr double kFar = 100.0 * 365 * 24 * 3600;  // a century
  return Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(std::min(seconds, kFar)));
}

}  // namespace

JobManager::JobManager(MeshStore& meshes, ShapeCache& cache, JobStore& store, JobManagerOptions options,
                       std::vector<std::string>* recovered_log)
    : meshes_(meshes),
      cache_(cache),
      store_(store),
      options_(with_server_id(std::move(options), store)),
      metrics_(options_.metrics),
      shared_(store.shared_queue()) {
  if (shared_) {
    // The database is the queue: nothing to take up here; a dead daemon's jobs come back to the
    // queue when their leases lapse. Leases name this process, not the server id (two daemons
    // may share one).
    worker_id_ = options_.server_id + "/" + random_server_id().substr(8);
    spdlog::info("shared queue: leases of this daemon name it {}", worker_id_);
    // Watchers here follow other daemons' jobs from now on, with or without workers.
    start_following();
  } else {
    if (auto next = store_.next_order()) next_order_ = *next;
    recover(recovered_log);
  }
  if (options_.start_workers) start();
}

void JobManager::start() {
  const std::lock_guard<std::mutex> lock(mutex_);
  if (!workers_.empty() || stopping_) return;
  const unsigned n = options_.workers == 0 ? default_thread_count() : options_.workers;
  for (unsigned i = 0; i < n; ++i) workers_.emplace_back([this] { shared_ ? shared_worker_loop() : worker_loop(); });
}

void JobManager::start_following() {
  {
    lease_thread_ = std::thread([this] { lease_loop(); });
    if (options_.notifications) {
      shared_->start_notifications(
          [this] {
            {
              const std::lock_guard<std::mutex> woken(mutex_);
              ++wake_generation_;
            }
            work_.notify_all();
          },
          [this](const std::string& job_id) {
            {
              const std::lock_guard<std::mutex> woken(mutex_);
              events_due_.insert(job_id);
            }
            lease_wake_.notify_all();
          });
    }
  }
}

JobManager::~JobManager() {
  shutdown(std::chrono::milliseconds(0));
  for (auto& w : workers_) {
    if (w.joinable()) w.join();
  }
  if (shared_) {
    shared_->stop_notifications();
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      lease_stopping_ = true;
    }
    lease_wake_.notify_all();
    if (lease_thread_.joinable()) lease_thread_.join();
  }
}

void JobManager::recover(std::vector<std::string>* log) {
  std::vector<std::string> skipped;
  auto stored = store_.load_all(&skipped);
  if (log) {
    for (const auto& id : skipped) log->push_back("job " + id + ": unreadable entry in the job database, removed");
  }
  if (!stored) {
    if (log) log->push_back("cannot read the job database: " + stored.error().message);
    return;
  }
  const std::lock_guard<std::mutex> lock(mutex_);
  for (auto& s : *stored) {
    auto record = std::make_shared<JobRecord>();
    record->order = s.order;
    record->snapshot = std::move(s.job);
    record->spec = record->snapshot.spec;
    next_order_ = std::max(next_order_, s.order + 1);
    record->quota_key = s.client.empty() ? client_quota_key(record->snapshot.owner) : s.client;
    record->fair = s.fair;
    if (record->finished()) {
      record->events.push_back({1, unix_now(), FinishedEvent{record->snapshot}});
      finished_order_.push_back(record->snapshot.id);
    } else {
      // Queued or interrupted while running: from scratch, in the old order and priority.
      ++active_per_client_[record->quota_key];
      fair_.restore(record->spec->priority, record->quota_key, record->fair);
      record->snapshot.state = JobState::kQueued;
      record->snapshot.started_unix = 0;
      record->snapshot.result.reset();
      if (record->spec->deadline_seconds > 0) {
        const double left = record->snapshot.submitted_unix + record->spec->deadline_seconds - unix_now();
        record->cancel.set_deadline(deadline_after(std::max(0.0, left)));
      }
      queue_.emplace(queue_key(*record), record);
      record->events.push_back({1, unix_now(), QueuedEvent{static_cast<std::uint32_t>(queue_.size() - 1)}});
    }
    jobs_.emplace(record->snapshot.id, record);
  }
  if (log && !stored->empty()) {
    log->push_back("recovered " + std::to_string(stored->size()) + " jobs (" + std::to_string(queue_.size()) +
                   " queued again)");
  }
  forget_old_jobs();
}

Result<JobSnapshot> JobManager::submit(JobSpec spec, const std::string& owner, const std::string& quota_key,
                                       std::unique_ptr<JobWatch>* watch) {
  auto descriptions = validate(spec, owner);
  if (!descriptions) return descriptions.error();
  return admit(std::move(spec), std::move(*descriptions), owner, quota_key, watch);
}

Result<std::pair<std::string, std::string>> JobManager::validate(JobSpec& spec, const std::string& owner) {
  const MatchOptions& options = spec.options;
  std::string descriptions[2];
  bool matrices[2] = {false, false};
  ShapeInput* sides[2] = {&spec.source, &spec.target};
  const char* names[2] = {"source", "target"};
  std::size_t vertices[2] = {0, 0};
  bool sizes_known = true;  // false for a stored mesh not parsed since the daemon started
  for (int k = 0; k < 2; ++k) {
    ShapeInput& in = *sides[k];
    switch (in.kind) {
      case ShapeInput::Kind::kMeshId: {
        auto m = meshes_.find_for(in.mesh_id, owner);
        if (!m) return Error{ErrorCode::kNotFound, std::string(names[k]) + ": " + m.error().message};
        descriptions[k] = in.mesh_id;
        vertices[k] = m->vertices;
        sizes_known = sizes_known && m->vertices > 0;
        break;
      }
      case ShapeInput::Kind::kInlineMesh: {
        auto put = meshes_.put(in.inline_bytes, in.inline_format, names[k], owner);
        if (!put) return put.error();
        // From here on the job refers to the stored mesh.
        in.kind = ShapeInput::Kind::kMeshId;
        in.mesh_id = put->first.id;
        in.inline_bytes.clear();
        in.inline_bytes.shrink_to_fit();
        descriptions[k] = put->first.id;
        vertices[k] = put->first.vertices;
        sizes_known = sizes_known && put->first.vertices > 0;
        break;
      }
      case ShapeInput::Kind::kGeodesics: {
        auto s = sample_set_of(in.geodesics, names[k]);
        if (!s) return s.error();
        if (s->size() != options.samples) {
          return invalid_argument(std::string(names[k]) + " geodesic matrix has " + std::to_string(s->size()) +
                                  " samples but the job asks for " + std::to_string(options.samples));
        }
        matrices[k] = true;
        if (spec.dense) return invalid_argument("dense needs meshes, not geodesic matrices");
        descriptions[k] = "geodesic matrix (" + std::to_string(s->size()) + " samples)";
        break;
      }
    }
  }
  if ((matrices[0] || matrices[1]) && options.adaptive) {
    return invalid_argument("adaptive sampling needs meshes: set adaptive_sampling = false for geodesic matrices");
  }
  if ((matrices[0] || matrices[1]) && options.landmarks_only) {
    return invalid_argument("landmarks need meshes (orientation), not geodesic matrices");
  }
  if (sizes_known) {
    if (Status s = check_job_memory(options, vertices[0], vertices[1], options_.max_job_bytes); !s) return s.error();
  }
  return std::make_pair(std::move(descriptions[0]), std::move(descriptions[1]));
}

void JobManager::start_queued(JobRecord& record, JobSpec spec, const std::pair<std::string, std::string>& descriptions,
                              const std::string& owner) const {
  char id[96];
  std::snprintf(id, sizeof id, "%s-%08llx", options_.server_id.c_str(), static_cast<unsigned long long>(record.order));
  JobSnapshot& job = record.snapshot;
  job.id = id;
  job.state = JobState::kQueued;
  job.submitted_unix = unix_now();
  job.source_description = descriptions.first;
  job.target_description = descriptions.second;
  job.owner = owner;
  record.spec = std::make_shared<const JobSpec>(std::move(spec));
  job.spec = record.spec;
  if (record.spec->deadline_seconds > 0) record.cancel.set_deadline(deadline_after(record.spec->deadline_seconds));
}

Result<JobSnapshot> JobManager::admit(JobSpec spec, std::pair<std::string, std::string> descriptions,
                                      const std::string& owner, const std::string& quota_key,
                                      std::unique_ptr<JobWatch>* watch) {
  if (shared_) return admit_shared(std::move(spec), std::move(descriptions), owner, quota_key, watch);
  auto record = std::make_shared<JobRecord>();
  record->quota_key = quota_key.empty() ? client_quota_key(owner) : quota_key;
  {
    // Admission: the queue's and the client's room are taken now, under the lock; the job is
    // committed to the database outside it.
    const std::lock_guard<std::mutex> lock(mutex_);
    if (stopping_) return Error{ErrorCode::kUnavailable, "the server is shutting down; submit to another server or later"};
    if (queue_.size() + committing_ >= options_.queue_size) {
      return Error{ErrorCode::kResourceExhausted,
                   "the queue is full (" + std::to_string(options_.queue_size) + " jobs waiting); try again later"};
    }
    if (auto it = active_per_client_.find(record->quota_key);
        it != active_per_client_.end() && it->second >= options_.max_jobs_per_client) {
      return Error{ErrorCode::kResourceExhausted,
                   "this client already has " + std::to_string(options_.max_jobs_per_client) +
                       " jobs queued or running (the server's per-client limit); wait for one to finish"};
    }
    ++active_per_client_[record->quota_key];
    ++committing_;
    record->order = next_order_++;
    const auto weight = options_.share_weights.find(record->quota_key);
    record->fair = fair_.admit(spec.priority, record->quota_key,
                               weight == options_.share_weights.end() ? kDefaultShareWeight : weight->second);
  }
  JobSnapshot& job = record->snapshot;
  start_queued(*record, std::move(spec), descriptions, owner);
  // Watched from before it can run (the record is not shared yet).
  if (watch) *watch = std::make_unique<JobWatch>(record);
  // Committed before the id is returned: a crash from here on loses nothing.
  const Status saved = store_.save({record->order, job, record->quota_key, record->fair});
  std::optional<Error> refused;
  std::uint32_t position = 0;
  JobSnapshot accepted;  // as queued (a worker may take it the moment the lock goes)
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    --committing_;
    if (!saved) {
      refused = Error{ErrorCode::kIo, "cannot record the job: " + saved.error().message};
    } else if (stopping_) {
      refused = Error{ErrorCode::kUnavailable, "the server is shutting down; submit to another server or later"};
    }
    if (refused) {
      if (auto it = active_per_client_.find(record->quota_key); it != active_per_client_.end() && --it->second == 0) {
        active_per_client_.erase(it);
      }
      fair_.ended(record->spec->priority, record->quota_key, record->fair);
    } else {
      queue_.emplace(queue_key(*record), record);
      jobs_.emplace(job.id, record);
      position = position_of(*record);
      const std::lock_guard<std::mutex> job_lock(record->mutex);
      (void)append_locked(*record, QueuedEvent{position});  // no listener yet: the record was not shared
      accepted = record->snapshot;
      accepted.queue_position = position;
    }
  }
  if (refused) {
    if (saved) (void)store_.remove(job.id);  // not accepted: it must not run after a restart
    if (watch) watch->reset();
    return *refused;
  }
  work_.notify_one();
  spdlog::info("job {} queued at position {} (priority {}, {} samples): {} -> {}", accepted.id, position,
               record->spec->priority, record->spec->options.samples, descriptions.first, descriptions.second);
  return accepted;
}

JobManager::QueueKey JobManager::queue_key(const JobRecord& record) {
  return {-record.spec->priority, record.fair.start, record.order};
}

std::uint32_t JobManager::position_of(const JobRecord& record) const {
  std::uint32_t ahead = 0;
  for (const auto& [key, r] : queue_) {
    if (r.get() == &record) return ahead;
    ++ahead;
  }
  return 0;
}

Result<std::shared_ptr<JobRecord>> JobManager::find(const std::string& job_id, const std::string& owner) const {
  std::shared_ptr<JobRecord> record;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    auto it = jobs_.find(job_id);
    if (it != jobs_.end()) record = it->second;
  }
  if (!record && shared_) record = load_remote(job_id);
  // Another client's job is as unknown as a job that never was: ids reveal nothing.
  bool visible = false;
  if (record) {
    const std::lock_guard<std::mutex> lock(record->mutex);
    visible = owner.empty() || record->snapshot.owner == owner;
  }
  if (!visible) return Error{ErrorCode::kNotFound, "unknown job '" + job_id.substr(0, 80) + "'"};
  return record;
}

Result<JobSnapshot> JobManager::get(const std::string& job_id, const std::string& owner) const {
  auto record = find(job_id, owner);
  if (!record) return record.error();
  std::uint32_t position = 0;
  if (shared_) {
    sync_remote(*record);
    if (auto p = shared_->queue_position(job_id)) position = *p;
  } else {
    const std::lock_guard<std::mutex> lock(mutex_);
    position = position_of(**record);
  }
  const std::lock_guard<std::mutex> lock((*record)->mutex);
  JobSnapshot out = (*record)->snapshot;
  if (out.state == JobState::kQueued) out.queue_position = position;
  return out;
}

std::vector<JobSnapshot> JobManager::list(std::size_t limit, const std::string& owner) const {
  if (shared_) {
    auto listed = shared_->list(limit, owner);
    if (listed) return std::move(*listed);
    spdlog::error("cannot list jobs: {}", listed.error().message);
    return {};
  }
  std::vector<std::shared_ptr<JobRecord>> records;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& [id, r] : jobs_) records.push_back(r);
  }
  std::sort(records.begin(), records.end(), [](const auto& a, const auto& b) { return a->order > b->order; });
  std::vector<JobSnapshot> out;
  for (const auto& r : records) {
    const std::lock_guard<std::mutex> lock(r->mutex);
    if (!owner.empty() && r->snapshot.owner != owner) continue;
    out.push_back(r->snapshot);
    out.back().result.reset();
    if (limit > 0 && out.size() >= limit) break;
  }
  return out;
}

Result<JobSnapshot> JobManager::cancel(const std::string& job_id, const std::string& owner) {
  auto record = find(job_id, owner);
  if (!record) return record.error();
  if (shared_) {
    bool here = false;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      here = running_.count(*record) > 0;
    }
    if (here) {
      // Its run ends cancelled and records that (finish_shared).
      (*record)->cancelled_by_client = true;
      (*record)->cancel.cancel();
      return get(job_id, owner);
    }
    StoredJob cancelled{(*record)->order, {}, (*record)->quota_key, (*record)->fair};
    {
      const std::lock_guard<std::mutex> lock((*record)->mutex);
      if ((*record)->finished()) return get(job_id, owner);
      cancelled.job = (*record)->snapshot;
    }
    cancelled.job.state = JobState::kCancelled;
    cancelled.job.finished_unix = unix_now();
    cancelled.job.error = Error{ErrorCode::kCancelled, "cancelled while queued"};
    auto took = shared_->finish_queued(cancelled);
    if (!took) return took.error();
    // Running on another daemon: its worker sees the request when it renews its lease.
    if (!*took) {
      auto asked = shared_->request_cancel(job_id);
      if (!asked) return asked.error();
    }
    return get(job_id, owner);
  }
  bool was_queued = false;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    for (auto it = queue_.begin(); it != queue_.end(); ++it) {
      if (it->second == *record) {
        queue_.erase(it);
        was_queued = true;
        break;
      }
    }
  }
  (*record)->cancelled_by_client = true;
  (*record)->cancel.cancel();
  if (was_queued) finish(**record, JobState::kCancelled, Error{ErrorCode::kCancelled, "cancelled while queued"}, std::nullopt);
  return get(job_id, owner);
}

Result<std::unique_ptr<JobWatch>> JobManager::watch(const std::string& job_id, const std::string& owner) const {
  auto record = find(job_id, owner);
  if (!record) return record.error();
  return std::make_unique<JobWatch>(std::move(*record));
}

void JobManager::finish(JobRecord& record, JobState state, const std::optional<Error>& error,
                        std::optional<MatchResult> result, bool geodesics_cached, bool persist) {
  if (shared_ && persist) {
    // Recorded in the database first: when another worker holds the job now, this run's end is
    // not the job's, and nothing of it is shown here.
    JobSnapshot final_state;
    {
      const std::lock_guard<std::mutex> lock(record.mutex);
      if (record.finished()) return;
      final_state = record.snapshot;
    }
    final_state.state = state;
    final_state.finished_unix = unix_now();
    final_state.result = result;
    final_state.geodesics_cached = final_state.result && geodesics_cached;
    final_state.error = error;
    if (!finish_shared(record, final_state)) return;
    persist = false;
  }
  StoredJob saved;
  std::string id;
  std::vector<std::function<void()>> wake;
  {
    const std::lock_guard<std::mutex> lock(record.mutex);
    if (record.finished()) return;
    id = record.snapshot.id;
    JobSnapshot& job = record.snapshot;
    job.state = state;
    job.finished_unix = unix_now();
    job.result = std::move(result);
    job.geodesics_cached = job.result && geodesics_cached;
    job.error = error;
    const double seconds = job.started_unix > 0 ? job.finished_unix - job.started_unix : 0.0;
    if (error) {
      spdlog::info("job {} {} after {:.2f} s: {}", job.id, job_state_name(state), seconds, error->message);
    } else {
      spdlog::info("job {} {} in {:.2f} s (D_iso {:.4f}, geodesics {})", job.id, job_state_name(state), seconds,
                   job.result ? job.result->d_iso : 0.0, job.geodesics_cached ? "cached" : "computed");
    }
    wake = append_locked(record, FinishedEvent{job});
    if (record.watchers == 0) compact_locked(record);
    if (persist) saved = {record.order, job, record.quota_key, record.fair};
  }
  call_all(wake);
  // The database is written outside the job's lock: watchers are woken first.
  if (persist) {
    if (Status s = store_.save(saved); !s) spdlog::error("job {}: {}", saved.job.id, s.error().message);
  }
  if (metrics_) {
    metrics_->job_finished(state == JobState::kSucceeded ? "succeeded"
                           : state == JobState::kFailed  ? "failed"
                                                         : "cancelled");
  }
  const std::lock_guard<std::mutex> lock(mutex_);
  if (auto it = active_per_client_.find(record.quota_key); it != active_per_client_.end() && it->second > 0) {
    if (--it->second == 0) active_per_client_.erase(it);
  }
  fair_.ended(record.spec->priority, record.quota_key, record.fair);
  finished_order_.push_back(id);
  forget_old_jobs();
}

void JobManager::forget_old_jobs() {
  while (finished_order_.size() > options_.max_jobs_kept) {
    jobs_.erase(finished_order_.front());
    finished_order_.pop_front();
  }
}

void JobManager::worker_loop() {
  for (;;) {
    std::shared_ptr<JobRecord> record;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      work_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping and nothing left
      record = queue_.begin()->second;
      queue_.erase(queue_.begin());
      fair_.started(record->spec->priority, record->fair);
      running_.insert(record);
    }
    run(record);
    const std::lock_guard<std::mutex> lock(mutex_);
    running_.erase(record);
    work_.notify_all();
  }
}

void JobManager::run(const std::shared_ptr<JobRecord>& record) {
  if (record->cancel.stop_requested()) {
    finish(*record, JobState::kCancelled, stopped_error(record->cancel, "the job"), std::nullopt);
    return;
  }
  {
    const std::lock_guard<std::mutex> lock(record->mutex);
    record->snapshot.state = JobState::kRunning;
    record->snapshot.started_unix = unix_now();
    spdlog::info("job {} running", record->snapshot.id);
  }
  auto outcome = execute_job(*record, {meshes_, cache_, metrics_, options_.max_job_bytes});
  if (!outcome) {
    const Error& e = outcome.error();
    const bool stopped = e.code == ErrorCode::kCancelled || e.code == ErrorCode::kDeadlineExceeded;
    // A job stopped by a shutdown (not by its client or deadline) runs again after a restart.
    bool shutting_down = false;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      shutting_down = stopping_;
    }
    const bool by_shutdown = stopped && shutting_down && !record->cancelled_by_client.load();
    if (shared_ && record->lease_lost && !record->cancelled_by_client.load()) {
      // Another worker took the job (this daemon could not renew in time): it runs there.
      const std::lock_guard<std::mutex> lock(mutex_);
      const std::lock_guard<std::mutex> job_lock(record->mutex);
      record->remote = true;
      remote_active_.insert(record);
      return;
    }
    if (shared_ && by_shutdown) {
      // Back to the shared queue at once: another daemon runs it, same seed, same result.
      flush_events(*record);
      if (Status s = shared_->release(worker_id_, record->snapshot.id); !s) spdlog::error("{}", s.error().message);
      finish(*record, JobState::kCancelled,
             Error{ErrorCode::kCancelled, "the server shut down while the job ran (it runs again on another server)"},
             std::nullopt, false, false);
      return;
    }
    finish(*record, stopped ? JobState::kCancelled : JobState::kFailed,
           by_shutdown ? Error{ErrorCode::kCancelled, "the server shut down while the job ran (it runs again after a restart)"} : e,
           std::nullopt, false, !by_shutdown);
    return;
  }
  {
    const std::lock_guard<std::mutex> lock(record->mutex);
    record->snapshot.dense_map = std::move(outcome->dense_map);
  }
  finish(*record, JobState::kSucceeded, std::nullopt, std::move(outcome->result), outcome->geodesics_cached);
}

void JobManager::shutdown(std::chrono::milliseconds grace) {
  std::vector<std::shared_ptr<JobRecord>> queued;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (!stopping_) {
      stopping_ = true;
      for (auto& [key, r] : queue_) queued.push_back(r);
      queue_.clear();
    }
  }
  for (auto& r : queued) {
    r->cancel.cancel();
    finish(*r, JobState::kCancelled,
           Error{ErrorCode::kCancelled, "the server shut down before the job ran (it runs again after a restart)"},
           std::nullopt, false, /*persist=*/false);
  }
  // Running jobs get the grace period, then are cancelled at their next check.
  const auto until = Clock::now() + grace;
  std::unique_lock<std::mutex> lock(mutex_);
  work_.wait_until(lock, until, [&] { return running_.empty(); });
  for (auto& r : running_) r->cancel.cancel();
  work_.notify_all();
}

bool JobManager::wait_idle(std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  return work_.wait_for(lock, timeout, [&] { return running_.empty(); });
}

std::size_t JobManager::queued() const {
  if (shared_) {
    auto counts = shared_->counts();
    return counts ? counts->queued : 0;
  }
  const std::lock_guard<std::mutex> lock(mutex_);
  return queue_.size();
}

LiveCounts JobManager::live_counts() const {
  LiveCounts out;
  if (shared_) {
    // Every daemon's queue (what an autoscaler reads); running jobs are this daemon's.
    if (auto counts = shared_->counts()) {
      out.queued_by_priority = counts->queued_by_priority;
      out.queued_by_client = counts->queued_by_client;
      out.oldest_queued_seconds = counts->oldest_queued_seconds;
    }
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      out.running = running_.size();
    }
    out.cache = cache_.stats();
    return out;
  }
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    const double now = unix_now();
    for (const auto& [key, record] : queue_) {
      ++out.queued_by_priority[-std::get<0>(key)];
      ++out.queued_by_client[record->quota_key];
      const std::lock_guard<std::mutex> job_lock(record->mutex);
      out.oldest_queued_seconds = std::max(out.oldest_queued_seconds, now - record->snapshot.submitted_unix);
    }
    out.running = running_.size();
  }
  out.cache = cache_.stats();
  return out;
}

std::size_t JobManager::workers() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return workers_.size();
}

std::size_t JobManager::running() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return running_.size();
}

}  // namespace isocorr::jobs

namespace isocorr::jobs {

Result<JobSnapshot> JobManager::admit_shared(JobSpec spec, std::pair<std::string, std::string> descriptions,
                                             const std::string& owner, const std::string& quota_key,
                                             std::unique_ptr<JobWatch>* watch) {
  auto record = std::make_shared<JobRecord>();
  record->quota_key = quota_key.empty() ? client_quota_key(owner) : quota_key;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (stopping_) return Error{ErrorCode::kUnavailable, "the server is shutting down; submit to another server or later"};
  }
  auto order = shared_->allocate_order();
  if (!order) return Error{ErrorCode::kIo, "cannot record the job: " + order.error().message};
  record->order = *order;
  JobSnapshot& job = record->snapshot;
  start_queued(*record, std::move(spec), descriptions, owner);
  record->remote = true;  // until a worker here claims it
  if (watch) *watch = std::make_unique<JobWatch>(record);
  const auto weight = options_.share_weights.find(record->quota_key);
  StoredJob stored{record->order, job, record->quota_key, {}};
  // Held until the record is in jobs_: a worker here may claim the job as soon as enqueue commits,
  // and adopt() (which takes this mutex too) must then find this record, the one the watcher
  // holds. Without it the run got a record of its own and this daemon's watcher followed it
  // through the database, each event ~50-90 ms late (isocorr_bench_service --database: the first
  // jobs of a burst on idle workers; p99 81-86 ms against SQLite's 10-19 ms).
  const std::lock_guard<std::mutex> sync(sync_mutex_);
  auto queued = shared_->enqueue(stored, weight == options_.share_weights.end() ? kDefaultShareWeight : weight->second,
                                 options_.queue_size, options_.max_jobs_per_client);
  if (!queued) {
    if (watch) watch->reset();
    const Error& e = queued.error();
    return e.code == ErrorCode::kIo ? Error{ErrorCode::kIo, "cannot record the job: " + e.message} : e;
  }
  record->fair = stored.fair;
  JobSnapshot accepted;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    jobs_.emplace(job.id, record);
    remote_active_.insert(record);
    ++wake_generation_;
    const std::lock_guard<std::mutex> job_lock(record->mutex);
    record->event_cursor = queued->event_cursor;
    (void)append_locked(*record, QueuedEvent{queued->position});  // no listener yet
    accepted = record->snapshot;
    accepted.queue_position = queued->position;
  }
  work_.notify_all();
  spdlog::info("job {} queued at position {} of the shared queue (priority {}, {} samples): {} -> {}", accepted.id,
               queued->position, record->spec->priority, record->spec->options.samples, descriptions.first,
               descriptions.second);
  return accepted;
}

void JobManager::shared_worker_loop() {
  for (;;) {
    std::uint64_t generation = 0;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      if (stopping_) return;
      generation = wake_generation_;
    }
    auto claimed = shared_->claim(worker_id_, options_.lease_seconds);
    if (!claimed) spdlog::warn("cannot claim a job: {}", claimed.error().message);
    if (!claimed || !*claimed) {
      std::unique_lock<std::mutex> lock(mutex_);
      work_.wait_for(lock, options_.poll_interval, [&] { return stopping_ || wake_generation_ != generation; });
      continue;
    }
    auto record = adopt(std::move(**claimed));
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      running_.insert(record);
    }
    run(record);
    const std::lock_guard<std::mutex> lock(mutex_);
    running_.erase(record);
    work_.notify_all();
  }
}

std::shared_ptr<JobRecord> JobManager::adopt(StoredJob claimed) {
  const std::lock_guard<std::mutex> sync(sync_mutex_);
  std::shared_ptr<JobRecord> record;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (auto it = jobs_.find(claimed.job.id); it != jobs_.end()) record = it->second;
    // A record whose earlier run here was stopped keeps its cancel token: a new one runs this time
    // (the old one, still followed, shows this run's events through the database).
    if (record && record->cancel.stop_requested()) record.reset();
    if (record) remote_active_.erase(record);
  }
  if (!record) {
    record = std::make_shared<JobRecord>();
    record->order = claimed.order;
    record->spec = claimed.job.spec;
    record->quota_key = claimed.client;
    record->fair = claimed.fair;
    record->snapshot = claimed.job;
    const std::lock_guard<std::mutex> lock(mutex_);
    jobs_[claimed.job.id] = record;
  }
  {
    const std::lock_guard<std::mutex> lock(record->mutex);
    record->remote = false;
    record->lease_lost = false;
    record->snapshot.state = JobState::kQueued;  // run() sets it running
    record->snapshot.result.reset();
    record->snapshot.error.reset();
    record->flushed_sequence = record->events.empty() ? 0 : record->events.back().sequence;
  }
  if (record->spec->deadline_seconds > 0) {
    const double left = claimed.job.submitted_unix + record->spec->deadline_seconds - unix_now();
    record->cancel.set_deadline(deadline_after(std::max(0.0, left)));
  }
  return record;
}

std::shared_ptr<JobRecord> JobManager::load_remote(const std::string& job_id) const {
  auto loaded = shared_->load(job_id);
  if (!loaded || !*loaded) {
    if (!loaded) spdlog::error("job {}: {}", job_id.substr(0, 80), loaded.error().message);
    return nullptr;
  }
  auto record = std::make_shared<JobRecord>();
  record->order = (*loaded)->order;
  record->spec = (*loaded)->job.spec;
  record->quota_key = (*loaded)->client;
  record->fair = (*loaded)->fair;
  record->snapshot = std::move((*loaded)->job);
  const bool finished = record->finished();
  // Its log so far comes from the database (sync_remote); a finished job's final event is
  // in the database too.
  record->snapshot.state = finished ? JobState::kQueued : record->snapshot.state;
  record->remote = true;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    auto [it, inserted] = jobs_.emplace(job_id, record);
    if (!inserted) return it->second;  // another call loaded it first
    remote_active_.insert(record);
  }
  sync_remote(record);
  return record;
}

void JobManager::sync_remote(const std::shared_ptr<JobRecord>& record) const {
  const std::lock_guard<std::mutex> sync(sync_mutex_);
  std::uint64_t cursor = 0;
  std::string id;
  {
    const std::lock_guard<std::mutex> lock(record->mutex);
    if (!record->remote || record->finished()) return;
    cursor = record->event_cursor;
    id = record->snapshot.id;
  }
  auto events = shared_->events_after(id, cursor, record->spec);
  if (!events) {
    spdlog::error("job {}: {}", id, events.error().message);
    return;
  }
  std::vector<std::function<void()>> wake;
  bool finished = false;
  {
    const std::lock_guard<std::mutex> lock(record->mutex);
    for (auto& [at, event] : *events) {
      record->event_cursor = at;
      if (auto* f = std::get_if<FinishedEvent>(&event.body)) {
        record->snapshot = f->job;
        record->snapshot.spec = record->spec;
        finished = true;
      }
      // Stamped when it happened on the daemon that ran it, not when it was read here.
      wake = append_locked(*record, std::move(event.body), event.time_unix);
      if (finished) break;
    }
    if (finished && record->watchers == 0) compact_locked(*record);
  }
  call_all(wake);
  if (finished) {
    const std::lock_guard<std::mutex> lock(mutex_);
    remote_active_.erase(record);
    finished_order_.push_back(id);
    return;
  }
  // Queued or running elsewhere: the state and start time from the queue's columns.
  auto row = shared_->load(id);
  if (!row || !*row) return;
  if (is_finished((*row)->job.state)) {
    // Ended without a stored final event (saved by a store call that writes none): its row is it.
    {
      const std::lock_guard<std::mutex> lock(record->mutex);
      if (record->finished()) return;
      record->snapshot = (*row)->job;
      wake = append_locked(*record, FinishedEvent{record->snapshot});
    }
    call_all(wake);
    const std::lock_guard<std::mutex> lock(mutex_);
    remote_active_.erase(record);
    finished_order_.push_back(id);
    return;
  }
  const std::lock_guard<std::mutex> lock(record->mutex);
  if (!record->finished()) {
    record->snapshot.state = (*row)->job.state;
    record->snapshot.started_unix = (*row)->job.started_unix;
  }
}

void JobManager::flush_events(JobRecord& record) {
  const std::lock_guard<std::mutex> flush(flush_mutex_);
  std::vector<JobEvent> pending;
  std::string id;
  {
    const std::lock_guard<std::mutex> lock(record.mutex);
    if (record.remote) return;
    id = record.snapshot.id;
    for (const JobEvent& e : record.events) {
      if (e.sequence > record.flushed_sequence && !e.is_finished()) pending.push_back(e);
    }
  }
  if (pending.empty()) return;
  auto stored = shared_->append_events(id, pending);
  if (!stored) {
    spdlog::warn("job {}: events not stored yet: {}", id, stored.error().message);
    return;
  }
  const std::lock_guard<std::mutex> lock(record.mutex);
  record.flushed_sequence = std::max(record.flushed_sequence, pending.back().sequence);
  record.event_cursor = std::max(record.event_cursor, *stored);
}

bool JobManager::finish_shared(JobRecord& record, const JobSnapshot& final_state) {
  flush_events(record);
  if (record.lease_lost) return false;
  auto took = shared_->finish(worker_id_, {record.order, final_state, record.quota_key, record.fair});
  if (took && *took) return true;
  spdlog::warn("job {}: {}; another server records its end", final_state.id,
               took ? "this server no longer holds its lease" : took.error().message);
  const std::lock_guard<std::mutex> lock(mutex_);
  const std::lock_guard<std::mutex> job_lock(record.mutex);
  record.remote = true;
  for (const auto& r : running_) {
    if (r.get() == &record) remote_active_.insert(r);
  }
  return false;
}

void JobManager::lease_loop() {
  using std::chrono::duration;
  const auto renew_every = std::chrono::duration_cast<Clock::duration>(duration<double>(options_.lease_seconds / 3));
  auto last_renew = Clock::now(), last_poll = Clock::now();
  for (;;) {
    std::vector<std::shared_ptr<JobRecord>> running, followed;
    std::set<std::string> due;
    bool poll = false;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      lease_wake_.wait_for(lock, std::chrono::milliseconds(50), [&] { return lease_stopping_ || !events_due_.empty(); });
      if (lease_stopping_) return;
      running.assign(running_.begin(), running_.end());
      due.swap(events_due_);
      poll = Clock::now() - last_poll >= options_.poll_interval;
      for (const auto& r : remote_active_) followed.push_back(r);
    }
    // This daemon's runs: their events to the database (watchers elsewhere read them there).
    for (const auto& r : running) flush_events(*r);
    if (Clock::now() - last_renew >= renew_every && !running.empty()) {
      last_renew = Clock::now();
      std::vector<std::string> ids;
      for (const auto& r : running) {
        const std::lock_guard<std::mutex> lock(r->mutex);
        if (!r->remote) ids.push_back(r->snapshot.id);
      }
      auto check = shared_->renew(worker_id_, ids, options_.lease_seconds);
      if (!check) {
        spdlog::warn("cannot renew leases: {}", check.error().message);
      } else {
        for (const auto& r : running) {
          const std::string& id = r->snapshot.id;  // set before the record was shared
          {
            // A run that ended since `running` was taken holds no lease any more: not lost.
            const std::lock_guard<std::mutex> lock(mutex_);
            if (!running_.count(r)) continue;
          }
          {
            const std::lock_guard<std::mutex> lock(r->mutex);
            if (r->finished()) continue;
          }
          if (std::find(check->lost.begin(), check->lost.end(), id) != check->lost.end()) {
            spdlog::warn("job {}: lease lost (another server took it); stopping this run", id);
            r->lease_lost = true;
            r->cancel.cancel();
          }
          if (std::find(check->cancel_requested.begin(), check->cancel_requested.end(), id) !=
              check->cancel_requested.end()) {
            r->cancelled_by_client = true;
            r->cancel.cancel();
          }
        }
      }
    }
    // Other daemons' jobs that someone here watches (or asks about): their new events.
    if (poll) last_poll = Clock::now();
    for (const auto& r : followed) {
      bool watched = false;
      std::string id;
      {
        const std::lock_guard<std::mutex> lock(r->mutex);
        watched = r->watchers > 0;
        id = r->snapshot.id;
      }
      if (watched && (poll || due.count(id))) sync_remote(r);
    }
  }
}

}  // namespace isocorr::jobs
