#include "isocorr/server/job_manager.h"

#include <chrono>

#include <spdlog/spdlog.h>

#include "isocorr/matching/correspondence.h"
#include "isocorr/util/parallel.h"
#include "isocorr/server/job_conversion.h"
#include "isocorr/server/status_mapping.h"

namespace isocorr::server {
namespace {

using Clock = std::chrono::steady_clock;

double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// Appends core's progress to a job's event log and wakes its watchers.
class EventSink final : public ProgressSink {
 public:
  EventSink(JobRecord& record, ServerMetrics* metrics) : record_(record), metrics_(metrics) {}
  void phase_started(Phase phase) override {
    v1::JobEvent e;
    e.mutable_phase_started()->set_phase(to_proto(phase));
    push(std::move(e));
  }
  void phase_finished(Phase phase, double seconds) override { finished(phase, seconds, false); }
  void finished(Phase phase, double seconds, bool cached) {
    if (metrics_ && !cached) metrics_->phase_finished(phase, seconds);
    v1::JobEvent e;
    auto* f = e.mutable_phase_finished();
    f->set_phase(to_proto(phase));
    f->set_seconds(seconds);
    f->set_cached(cached);
    push(std::move(e));
  }
  void generation(Phase phase, const GenerationStats& s) override {
    if (metrics_ && phase == Phase::kGeneticAlgorithm) metrics_->generation();
    v1::JobEvent e;
    auto* g = e.mutable_generation();
    g->set_generation(s.generation);
    g->set_best_fitness(s.best_fitness);
    g->set_best_d_iso(s.best_d_iso);
    g->set_mean_fitness(s.mean_fitness);
    g->set_elapsed_seconds(s.elapsed_seconds);
    g->set_phase(to_proto(phase));
    push(std::move(e));
  }
  void adaptive_iteration(const AdaptiveSamplingStats& s) override {
    v1::JobEvent e;
    auto* a = e.mutable_adaptive_iteration();
    a->set_iteration(s.iteration);
    a->set_moved(s.moved);
    a->set_energy(s.energy);
    a->set_d_iso(s.d_iso);
    a->set_elapsed_seconds(s.elapsed_seconds);
    push(std::move(e));
  }
  void bijection_chosen(const BijectionChoiceStats& s) override {
    v1::JobEvent e;
    auto* b = e.mutable_bijection_chosen();
    b->set_extremity_matches(static_cast<std::uint32_t>(s.extremity_matches));
    b->set_alternatives(static_cast<std::uint32_t>(s.alternatives));
    b->set_finalists(static_cast<std::uint32_t>(s.finalists));
    b->set_chosen(static_cast<std::uint32_t>(s.chosen));
    b->set_orientation(s.orientation);
    b->set_runner_up_gap(s.runner_up_gap);
    b->set_ambiguous(s.ambiguous);
    push(std::move(e));
  }

 private:
  void push(v1::JobEvent e) {
    const std::lock_guard<std::mutex> lock(record_.mutex);
    e.set_job_id(record_.job.job_id());
    e.set_sequence(record_.events.size() + 1);
    e.set_time_unix(unix_now());
    record_.events.push_back(std::move(e));
    record_.changed.notify_all();
  }
  JobRecord& record_;
  ServerMetrics* metrics_;
};

Error stopped_error(const CancelToken& cancel, const std::string& what) {
  return cancel.cancelled() ? Error{ErrorCode::kCancelled, what + " was cancelled"}
                            : Error{ErrorCode::kDeadlineExceeded, what + " passed its deadline"};
}

// A side of a job, ready to run: a prepared mesh or a sample set from a matrix.
struct ResolvedShape {
  std::shared_ptr<const PreparedShape> prepared;
  std::optional<SampleSet> samples;
  const SampleSet& sample_set() const { return prepared ? prepared->samples : *samples; }
};

Result<SampleSet> sample_set_of(const v1::GeodesicMatrix& m, const char* side) {
  std::vector<std::uint32_t> vertices(m.sample_vertices().begin(), m.sample_vertices().end());
  const std::size_t n = vertices.size();
  if (static_cast<std::size_t>(m.distances_size()) != n * n) {
    return invalid_argument(std::string(side) + " geodesic matrix: " + std::to_string(m.distances_size()) +
                            " distances for " + std::to_string(n) + " samples (expected " + std::to_string(n * n) + ")");
  }
  std::vector<double> d(m.distances().begin(), m.distances().end());
  auto s = SampleSet::from_matrix(std::move(vertices), d, m.diameter());
  if (!s) return Error{s.error().code, std::string(side) + " geodesic matrix: " + s.error().message};
  return s;
}

}  // namespace

JobManager::JobManager(MeshStore& meshes, ShapeCache& cache, JobStore& store, JobManagerOptions options,
                       std::vector<std::string>* recovered_log)
    : meshes_(meshes), cache_(cache), store_(store), options_(std::move(options)), metrics_(options_.metrics) {
  if (options_.server_id.empty()) {
    auto stored = store_.server_id();
    options_.server_id = stored ? *stored : random_server_id();
  }
  if (auto next = store_.next_order()) next_order_ = *next;
  recover(recovered_log);
  const unsigned n = options_.workers == 0 ? default_thread_count() : options_.workers;
  for (unsigned i = 0; i < n; ++i) workers_.emplace_back([this] { worker_loop(); });
}

JobManager::~JobManager() {
  shutdown(std::chrono::milliseconds(0));
  for (auto& w : workers_) {
    if (w.joinable()) w.join();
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
    record->job = std::move(s.job);
    record->request = std::move(s.request);
    next_order_ = std::max(next_order_, s.order + 1);
    v1::JobEvent e;
    e.set_job_id(record->job.job_id());
    e.set_sequence(1);
    e.set_time_unix(unix_now());
    if (record->finished()) {
      *e.mutable_finished() = record->job;
      record->events.push_back(std::move(e));
      finished_order_.push_back(record->job.job_id());
    } else {
      // Queued or interrupted while running: from scratch, in the old order and priority.
      record->quota_key = client_quota_key(record->job.owner());
      ++active_per_client_[record->quota_key];
      record->job.set_state(v1::JOB_STATE_QUEUED);
      record->job.set_started_unix(0);
      record->job.clear_result();
      if (record->job.options().deadline_seconds() > 0) {
        const double left = record->job.submitted_unix() + record->job.options().deadline_seconds() - unix_now();
        record->cancel.set_deadline(Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                       std::chrono::duration<double>(std::max(0.0, left))));
      }
      queue_.emplace(std::make_pair(-static_cast<std::int64_t>(record->job.options().priority()), record->order), record);
      e.mutable_queued()->set_position(static_cast<std::uint32_t>(queue_.size() - 1));
      record->events.push_back(std::move(e));
    }
    jobs_.emplace(record->job.job_id(), record);
  }
  if (log && !stored->empty()) {
    log->push_back("recovered " + std::to_string(stored->size()) + " jobs (" + std::to_string(queue_.size()) +
                   " queued again)");
  }
  forget_old_jobs();
}

Result<v1::Job> JobManager::submit(const v1::SubmitJobRequest& request, const std::string& owner,
                                   const std::string& quota_key) {
  auto options = to_match_options(request.options(), options_.max_samples);
  if (!options) return options.error();
  v1::SubmitJobRequest stored = request;
  std::string descriptions[2];
  bool matrices[2] = {false, false};
  v1::ShapeInput* sides[2] = {stored.mutable_source(), stored.mutable_target()};
  const char* names[2] = {"source", "target"};
  std::size_t vertices[2] = {0, 0};
  bool sizes_known = true;  // false for a stored mesh not parsed since the daemon started
  for (int k = 0; k < 2; ++k) {
    v1::ShapeInput& in = *sides[k];
    switch (in.kind_case()) {
      case v1::ShapeInput::kMeshId: {
        auto m = meshes_.find_for(in.mesh_id(), owner);
        if (!m) return Error{ErrorCode::kNotFound, std::string(names[k]) + ": " + m.error().message};
        descriptions[k] = in.mesh_id();
        vertices[k] = m->vertices;
        sizes_known = sizes_known && m->vertices > 0;
        break;
      }
      case v1::ShapeInput::kInlineMesh: {
        auto format = to_mesh_format(in.inline_mesh().format());
        if (!format) return Error{format.error().code, std::string(names[k]) + ": " + format.error().message};
        auto put = meshes_.put(in.inline_mesh().data(), *format, names[k], owner);
        if (!put) return put.error();
        in.set_mesh_id(put->first.id);  // from here on the job refers to the stored mesh
        descriptions[k] = put->first.id;
        vertices[k] = put->first.vertices;
        sizes_known = sizes_known && put->first.vertices > 0;
        break;
      }
      case v1::ShapeInput::kGeodesics: {
        auto s = sample_set_of(in.geodesics(), names[k]);
        if (!s) return s.error();
        if (s->size() != options->samples) {
          return invalid_argument(std::string(names[k]) + " geodesic matrix has " + std::to_string(s->size()) +
                                  " samples but the job asks for " + std::to_string(options->samples));
        }
        matrices[k] = true;
        descriptions[k] = "geodesic matrix (" + std::to_string(s->size()) + " samples)";
        break;
      }
      default: return invalid_argument(std::string(names[k]) + " is missing (a mesh id, an inline mesh or a geodesic matrix)");
    }
  }
  if ((matrices[0] || matrices[1]) && options->adaptive) {
    return invalid_argument("adaptive sampling needs meshes: set adaptive_sampling = false for geodesic matrices");
  }
  if ((matrices[0] || matrices[1]) && options->landmarks_only) {
    return invalid_argument("landmarks need meshes (orientation), not geodesic matrices");
  }
  if (sizes_known) {
    if (Status s = check_memory(*options, vertices[0], vertices[1]); !s) return s.error();
  }

  auto record = std::make_shared<JobRecord>();
  const std::lock_guard<std::mutex> lock(mutex_);
  if (stopping_) return Error{ErrorCode::kCancelled, "the server is shutting down"};
  if (queue_.size() >= options_.queue_size) {
    return Error{ErrorCode::kResourceExhausted,
                 "the queue is full (" + std::to_string(options_.queue_size) + " jobs waiting); try again later"};
  }
  record->quota_key = quota_key.empty() ? client_quota_key(owner) : quota_key;
  if (auto it = active_per_client_.find(record->quota_key);
      it != active_per_client_.end() && it->second >= options_.max_jobs_per_client) {
    return Error{ErrorCode::kResourceExhausted,
                 "this client already has " + std::to_string(options_.max_jobs_per_client) +
                     " jobs queued or running (the server's per-client limit); wait for one to finish"};
  }
  record->order = next_order_++;
  char id[64];
  std::snprintf(id, sizeof id, "%s-%08llx", options_.server_id.c_str(), static_cast<unsigned long long>(record->order));
  record->job.set_job_id(id);
  record->job.set_state(v1::JOB_STATE_QUEUED);
  *record->job.mutable_options() = request.options();
  record->job.set_submitted_unix(unix_now());
  record->job.set_source_description(descriptions[0]);
  record->job.set_target_description(descriptions[1]);
  record->job.set_owner(owner);
  record->request = std::move(stored);
  if (request.options().deadline_seconds() > 0) {
    record->cancel.set_deadline(Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                   std::chrono::duration<double>(request.options().deadline_seconds())));
  }
  // Committed before the id is returned: a crash from here on loses nothing.
  if (Status s = store_.save(record->order, record->job, record->request); !s) {
    return Error{ErrorCode::kIo, "cannot record the job: " + s.error().message};
  }
  queue_.emplace(std::make_pair(-static_cast<std::int64_t>(request.options().priority()), record->order), record);
  jobs_.emplace(record->job.job_id(), record);
  ++active_per_client_[record->quota_key];
  const std::uint32_t position = position_of(*record);
  {
    const std::lock_guard<std::mutex> job_lock(record->mutex);
    v1::JobEvent e;
    e.set_job_id(record->job.job_id());
    e.set_sequence(1);
    e.set_time_unix(unix_now());
    e.mutable_queued()->set_position(position);
    record->events.push_back(std::move(e));
  }
  work_.notify_one();
  spdlog::info("job {} queued at position {} (priority {}, {} samples): {} -> {}", record->job.job_id(), position,
               request.options().priority(), options->samples, descriptions[0], descriptions[1]);
  v1::Job out = record->job;
  out.set_queue_position(position);
  return out;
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
  const std::lock_guard<std::mutex> lock(mutex_);
  auto it = jobs_.find(job_id);
  // Another client's job is as unknown as a job that never was: ids reveal nothing.
  if (it == jobs_.end() || (!owner.empty() && it->second->job.owner() != owner)) {
    return Error{ErrorCode::kNotFound, "unknown job '" + job_id.substr(0, 80) + "'"};
  }
  return it->second;
}

Result<v1::Job> JobManager::get(const std::string& job_id, const std::string& owner) const {
  auto record = find(job_id, owner);
  if (!record) return record.error();
  std::uint32_t position = 0;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    position = position_of(**record);
  }
  const std::lock_guard<std::mutex> lock((*record)->mutex);
  v1::Job out = (*record)->job;
  if (out.state() == v1::JOB_STATE_QUEUED) out.set_queue_position(position);
  return out;
}

std::vector<v1::Job> JobManager::list(std::size_t limit, const std::string& owner) const {
  std::vector<std::shared_ptr<JobRecord>> records;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& [id, r] : jobs_) {
      if (owner.empty() || r->job.owner() == owner) records.push_back(r);
    }
  }
  std::sort(records.begin(), records.end(), [](const auto& a, const auto& b) { return a->order > b->order; });
  if (limit > 0 && records.size() > limit) records.resize(limit);
  std::vector<v1::Job> out;
  for (const auto& r : records) {
    const std::lock_guard<std::mutex> lock(r->mutex);
    out.push_back(r->job);
    out.back().clear_result();
  }
  return out;
}

Result<v1::Job> JobManager::cancel(const std::string& job_id, const std::string& owner) {
  auto record = find(job_id, owner);
  if (!record) return record.error();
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
  if (was_queued) finish(**record, v1::JOB_STATE_CANCELLED, Error{ErrorCode::kCancelled, "cancelled while queued"}, nullptr);
  return get(job_id, owner);
}

bool JobManager::wait_events(JobRecord& record, std::uint64_t next_sequence, std::vector<v1::JobEvent>& out,
                             std::chrono::steady_clock::time_point until) const {
  std::unique_lock<std::mutex> lock(record.mutex);
  record.changed.wait_until(lock, until, [&] { return record.events.size() >= next_sequence || record.finished(); });
  for (std::size_t i = next_sequence - 1; i < record.events.size(); ++i) out.push_back(record.events[i]);
  const bool last_seen = !record.events.empty() && record.events.back().has_finished() &&
                         next_sequence - 1 + out.size() >= record.events.size();
  return !last_seen;
}

void JobManager::finish(JobRecord& record, v1::JobState state, const std::optional<Error>& error,
                        const v1::JobResult* result, bool persist) {
  {
    const std::lock_guard<std::mutex> lock(record.mutex);
    if (record.finished()) return;
    record.job.set_state(state);
    record.job.set_finished_unix(unix_now());
    if (result) *record.job.mutable_result() = *result;
    const double seconds = record.job.started_unix() > 0 ? record.job.finished_unix() - record.job.started_unix() : 0.0;
    if (error) {
      spdlog::info("job {} {} after {:.2f} s: {}", record.job.job_id(), v1::JobState_Name(state), seconds, error->message);
    } else {
      spdlog::info("job {} {} in {:.2f} s (D_iso {:.4f}, geodesics {})", record.job.job_id(), v1::JobState_Name(state),
                   seconds, result ? result->d_iso() : 0.0,
                   result && result->times().geodesics_cached() ? "cached" : "computed");
    }
    if (error) {
      record.job.mutable_error()->set_code(static_cast<int>(to_grpc_code(error->code)));
      record.job.mutable_error()->set_message(error->message);
    }
    v1::JobEvent e;
    e.set_job_id(record.job.job_id());
    e.set_sequence(record.events.size() + 1);
    e.set_time_unix(unix_now());
    *e.mutable_finished() = record.job;
    record.events.push_back(std::move(e));
    if (persist) {
      if (Status s = store_.save(record.order, record.job, record.request); !s) {
        spdlog::error("job {}: {}", record.job.job_id(), s.error().message);
      }
    }
    record.changed.notify_all();
  }
  if (metrics_) {
    metrics_->job_finished(state == v1::JOB_STATE_SUCCEEDED ? "succeeded"
                           : state == v1::JOB_STATE_FAILED  ? "failed"
                                                            : "cancelled");
  }
  const std::lock_guard<std::mutex> lock(mutex_);
  if (auto it = active_per_client_.find(record.quota_key); it != active_per_client_.end() && it->second > 0) {
    if (--it->second == 0) active_per_client_.erase(it);
  }
  finished_order_.push_back(record.job.job_id());
  forget_old_jobs();
}

Status JobManager::check_memory(const MatchOptions& options, std::size_t source_vertices,
                                std::size_t target_vertices) const {
  const std::size_t bytes = estimate_match_bytes(source_vertices, target_vertices, options);
  if (bytes <= options_.max_job_bytes) return Ok{};
  return Error{ErrorCode::kResourceExhausted,
               "the job would need about " + std::to_string(bytes >> 20) + " MiB (" + std::to_string(source_vertices) +
                   " and " + std::to_string(target_vertices) + " vertices, " + std::to_string(options.samples) +
                   " samples), above the server's per-job limit of " + std::to_string(options_.max_job_bytes >> 20) +
                   " MiB; use fewer samples or smaller meshes"};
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
    finish(*record, v1::JOB_STATE_CANCELLED, stopped_error(record->cancel, "the job"), nullptr);
    return;
  }
  v1::SubmitJobRequest request;
  {
    const std::lock_guard<std::mutex> lock(record->mutex);
    record->job.set_state(v1::JOB_STATE_RUNNING);
    record->job.set_started_unix(unix_now());
    spdlog::info("job {} running", record->job.job_id());
    request = record->request;
  }
  EventSink sink(*record, metrics_);
  const auto fail = [&](const Error& e) {
    const bool stopped = e.code == ErrorCode::kCancelled || e.code == ErrorCode::kDeadlineExceeded;
    // A job stopped by a shutdown (not by its client or deadline) runs again after a restart.
    bool shutting_down = false;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      shutting_down = stopping_;
    }
    const bool by_shutdown = stopped && shutting_down && !record->cancelled_by_client.load();
    finish(*record, stopped ? v1::JOB_STATE_CANCELLED : v1::JOB_STATE_FAILED,
           by_shutdown ? Error{ErrorCode::kCancelled, "the server shut down while the job ran (it runs again after a restart)"} : e,
           nullptr, !by_shutdown);
  };
  auto options = to_match_options(request.options(), options_.max_samples);
  if (!options) return fail(options.error());

  // Loading and geodesics: from the cache when another job prepared the same mesh.
  const auto t0 = Clock::now();
  ResolvedShape shapes[2];
  const v1::ShapeInput* inputs[2] = {&request.source(), &request.target()};
  double loading = 0, geodesics = 0;
  bool all_cached = true;
  sink.phase_started(Phase::kGeodesics);
  // First what is already known (matrices, cached shapes) and the meshes to prepare, so that
  // the memory estimate is checked with the real sizes before anything big is built.
  std::optional<TriangleMesh> loaded[2];
  std::size_t vertices[2] = {0, 0};
  // Shapes prepared differently (another method, landmarks' coarse copies) are cached apart.
  const auto cache_key = [&](const v1::ShapeInput& in) { return in.mesh_id() + "#" + preparation_key(*options); };
  for (int k = 0; k < 2; ++k) {
    const v1::ShapeInput& in = *inputs[k];
    if (in.kind_case() == v1::ShapeInput::kGeodesics) {
      auto s = sample_set_of(in.geodesics(), k == 0 ? "source" : "target");
      if (!s) return fail(s.error());
      shapes[k].samples = std::move(*s);
      continue;
    }
    if (auto hit = cache_.find(cache_key(in), options->samples)) {
      shapes[k].prepared = std::move(hit);
      continue;
    }
    all_cached = false;
    const auto tl = Clock::now();
    auto mesh = meshes_.load(in.mesh_id());
    if (!mesh) return fail(mesh.error());
    loading += std::chrono::duration<double>(Clock::now() - tl).count();
    vertices[k] = mesh->n_vertices();
    loaded[k].emplace(std::move(*mesh));
  }
  if (Status s = check_memory(*options, vertices[0], vertices[1]); !s) return fail(s.error());
  for (int k = 0; k < 2; ++k) {
    if (!loaded[k]) continue;
    const v1::ShapeInput& in = *inputs[k];
    const auto tg = Clock::now();
    auto prepared = prepare_for_match(std::move(*loaded[k]), *options, &record->cancel);
    loaded[k].reset();
    if (!prepared) {
      Error e = prepared.error();
      e.message = std::string(k == 0 ? "source: " : "target: ") + e.message;
      return fail(e);
    }
    geodesics += std::chrono::duration<double>(Clock::now() - tg).count();
    auto shared = std::make_shared<const PreparedShape>(std::move(*prepared));
    cache_.insert(cache_key(in), options->samples, shared);
    shapes[k].prepared = std::move(shared);
  }
  sink.finished(Phase::kGeodesics, geodesics, all_cached);
  if (record->cancel.stop_requested()) return fail(stopped_error(record->cancel, "the job"));

  Result<MatchResult> result = Error{ErrorCode::kInternal, "not run"};
  if (shapes[0].prepared && shapes[1].prepared) {
    result = match_prepared(*shapes[0].prepared, *shapes[1].prepared, *options, &sink, &record->cancel);
  } else {
    result = match_sample_sets(shapes[0].sample_set(), shapes[1].sample_set(), *options, &sink, &record->cancel);
  }
  if (!result) return fail(result.error());
  result->times.loading = loading;
  result->times.geodesics = geodesics;
  result->times.total = std::chrono::duration<double>(Clock::now() - t0).count();
  v1::JobResult proto = isocorr::to_proto(*result);
  proto.mutable_times()->set_geodesics_cached(all_cached);
  finish(*record, v1::JOB_STATE_SUCCEEDED, std::nullopt, &proto);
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
    finish(*r, v1::JOB_STATE_CANCELLED,
           Error{ErrorCode::kCancelled, "the server shut down before the job ran (it runs again after a restart)"},
           nullptr, /*persist=*/false);
  }
  // Running jobs get the grace period, then are cancelled at their next check.
  const auto until = Clock::now() + grace;
  std::unique_lock<std::mutex> lock(mutex_);
  work_.wait_until(lock, until, [&] { return running_.empty(); });
  for (auto& r : running_) r->cancel.cancel();
  work_.notify_all();
}

std::size_t JobManager::queued() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return queue_.size();
}

LiveCounts JobManager::live_counts() const {
  LiveCounts out;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& [key, record] : queue_) ++out.queued_by_priority[-key.first];
    out.running = running_.size();
  }
  out.cache = cache_.stats();
  return out;
}

std::size_t JobManager::running() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return running_.size();
}

}  // namespace isocorr::server
