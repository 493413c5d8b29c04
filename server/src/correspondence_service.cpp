#include "isocorr/server/correspondence_service.h"

#include <spdlog/spdlog.h>

#include <cctype>
#include <deque>
#include <chrono>
#include <thread>

#include "isocorr/jobs/event_log.h"
#include "isocorr/jobs/job_conversion.h"
#include "isocorr/server/status_mapping.h"

namespace isocorr::server {

// This edge converts the job layer's types and calls it in every handler.
using namespace ::isocorr::jobs;

grpc::Status CorrespondenceService::authenticate(const grpc::ServerContextBase* context, std::string* owner) const {
  owner->clear();
  if (!tokens_) return grpc::Status::OK;
  const auto& metadata = context->client_metadata();
  auto it = metadata.find("authorization");
  if (it == metadata.end()) {
    return {grpc::StatusCode::UNAUTHENTICATED, "this server needs a token: authorization: Bearer TOKEN"};
  }
  auto name = tokens_->client_of(std::string_view(it->second.data(), it->second.size()));
  if (!name) return {grpc::StatusCode::UNAUTHENTICATED, "unknown token"};
  *owner = std::move(*name);
  return grpc::Status::OK;
}

grpc::Status CorrespondenceService::observe(grpc::Status status) const {
  // A watcher that goes away is not a refusal.
  if (metrics_ && !status.ok() && status.error_code() != grpc::StatusCode::CANCELLED) {
    metrics_->rejected(static_cast<int>(status.error_code()));
  }
  return status;
}

grpc::Status CorrespondenceService::UploadMesh(grpc::ServerContext* context,
                                               grpc::ServerReader<v1::UploadMeshRequest>* reader,
                                               v1::MeshRef* response) {
  std::string owner;
  if (grpc::Status s = authenticate(context, &owner); !s.ok()) return observe(s);
  v1::UploadMeshRequest part;
  if (!reader->Read(&part) || !part.has_header()) {
    return observe({grpc::StatusCode::INVALID_ARGUMENT, "an upload starts with a header (format and size)"});
  }
  const v1::MeshHeader header = part.header();
  auto format = to_mesh_format(header.format());
  if (!format) return observe(to_grpc_status(format.error()));
  if (header.size_bytes() > max_upload_bytes_) {
    return observe({grpc::StatusCode::RESOURCE_EXHAUSTED, "upload of " + std::to_string(header.size_bytes()) +
                                                              " bytes is above the server's limit of " +
                                                              std::to_string(max_upload_bytes_)});
  }
  std::string expected_hash = header.sha256();
  if (expected_hash.rfind("sha256:", 0) == 0) expected_hash = expected_hash.substr(7);
  for (char& c : expected_hash) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (!expected_hash.empty() &&
      (expected_hash.size() != 64 || expected_hash.find_first_not_of("0123456789abcdef") != std::string::npos)) {
    return observe({grpc::StatusCode::INVALID_ARGUMENT, "the header's sha256 is not 64 hexadecimal digits"});
  }
  // Spooled to disk as the chunks arrive, within the bound on uploads in progress; an upload
  // idle for longer than the limit is cancelled by the spool's watchdog.
  auto upload = uploads_.begin(static_cast<std::size_t>(header.size_bytes()), [context] { context->TryCancel(); });
  if (!upload) return observe(to_grpc_status(upload.error()));
  while (reader->Read(&part)) {
    if (!part.has_chunk()) return observe({grpc::StatusCode::INVALID_ARGUMENT, "a second header in one upload"});
    if ((*upload)->received() + part.chunk().size() > header.size_bytes()) {
      return observe({grpc::StatusCode::INVALID_ARGUMENT, "the upload sent more bytes than its header declared (" +
                                                              std::to_string(header.size_bytes()) + ")"});
    }
    if (Status s = (*upload)->append(part.chunk()); !s) return observe(to_grpc_status(s.error()));
  }
  if ((*upload)->timed_out()) {
    spdlog::warn("upload from {} dropped: idle for more than {} ms after {} of {} bytes", context->peer(),
                 uploads_.limits().idle_timeout.count(), (*upload)->received(), header.size_bytes());
    return observe({grpc::StatusCode::DEADLINE_EXCEEDED,
                    "the upload sent nothing for " + std::to_string(uploads_.limits().idle_timeout.count() / 1000) +
                        " s and was dropped"});
  }
  if ((*upload)->received() != header.size_bytes()) {
    return observe({grpc::StatusCode::INVALID_ARGUMENT, "the upload stopped after " +
                                                            std::to_string((*upload)->received()) + " of " +
                                                            std::to_string(header.size_bytes()) + " bytes"});
  }
  const std::string received = (*upload)->sha256_hex();
  if (!expected_hash.empty()) {
    if (received != expected_hash) {
      return observe({grpc::StatusCode::INVALID_ARGUMENT, "the upload's bytes have SHA-256 " + received +
                                                              " but its header says " + expected_hash +
                                                              " (chunks lost, reordered or corrupted); nothing was stored"});
    }
  }
  auto read_back = (*upload)->bytes();
  if (!read_back) return observe(to_grpc_status(read_back.error()));
  const std::string bytes = std::move(*read_back);
  const std::string name = header.name().empty() ? "uploaded mesh" : header.name().substr(0, 200);
  auto put = meshes_.put(bytes, *format, name, owner, received);  // hashed on the way in
  if (!put) return observe(to_grpc_status(put.error()));
  if (metrics_) metrics_->uploaded(bytes.size());
  response->set_mesh_id(put->first.id);
  response->set_size_bytes(put->first.size_bytes);
  response->set_vertices(static_cast<std::uint32_t>(put->first.vertices));
  response->set_faces(static_cast<std::uint32_t>(put->first.faces));
  response->set_already_stored(put->second);
  return observe(grpc::Status::OK);
}

std::string CorrespondenceService::quota_key(const grpc::ServerContextBase& context, const std::string& owner) {
  if (!owner.empty()) return client_quota_key(owner);
  // Without tokens, clients are told apart by host: "ipv4:10.0.0.7:53122" -> "ipv4:10.0.0.7".
  const std::string peer = context.peer();
  const auto colon = peer.rfind(':');
  const auto scheme = peer.find(':');
  return "peer:" + (colon != std::string::npos && colon != scheme ? peer.substr(0, colon) : peer);
}

grpc::Status CorrespondenceService::SubmitJob(grpc::ServerContext* context, const v1::SubmitJobRequest* request,
                                              v1::Job* response) {
  std::string owner;
  if (grpc::Status s = authenticate(context, &owner); !s.ok()) return observe(s);
  auto spec = to_job_spec(*request, jobs_.max_samples());
  if (!spec) return observe(to_grpc_status(spec.error()));
  auto job = jobs_.submit(std::move(*spec), owner, quota_key(*context, owner));
  if (!job) return observe(to_grpc_status(job.error()));
  *response = to_proto(*job);
  return observe(grpc::Status::OK);
}

// One watch stream on gRPC's callback API: no thread of its own. It is woken by the job's events
// (JobWatch::on_event, on the worker thread: it only starts a write when none is in flight) and
// by its own write completions, and writes the job's log in order, then ends.
class WatchReactor final : public grpc::ServerWriteReactor<v1::JobEvent> {
 public:
  WatchReactor(CorrespondenceService& service, std::unique_ptr<JobWatch> watch, std::string job_id,
               v1::JobEvent first)
      : service_(service), watch_(std::move(watch)), job_id_(std::move(job_id)),
        waker_(std::make_shared<Waker>()) {
    waker_->reactor = this;
    queue_.push_back(std::move(first));
    service_.add_reactor(this);
    // On the job's worker thread: only hand the stream to the service's pump thread (once until
    // it has run), never write from here, so that a job does not slow down with its watchers.
    watch_->on_event([w = waker_] {
      const std::lock_guard<std::mutex> lock(w->mutex);
      if (w->reactor && !w->reactor->scheduled_.exchange(true)) w->reactor->service_.schedule(w->reactor);
    });
    pump();
  }
  // Ends the stream once what is left of the log is written (shutdown).
  void wake() { pump(); }
  void OnWriteDone(bool ok) override {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      writing_ = false;
      if (!ok) finish_locked({grpc::StatusCode::CANCELLED, "the watcher went away"});
    }
    pump();
  }
  void OnCancel() override {
    const std::lock_guard<std::mutex> lock(mutex_);
    cancelled_ = true;
    if (!writing_) finish_locked({grpc::StatusCode::CANCELLED, "the watcher went away"});
  }
  void OnDone() override {
    {
      const std::lock_guard<std::mutex> lock(waker_->mutex);  // no wake runs, none will
      waker_->reactor = nullptr;
    }
    service_.remove_reactor(this);
    delete this;
  }

 private:
  struct Waker {
    std::mutex mutex;
    WatchReactor* reactor = nullptr;
  };
  // Starts the next write when none is in flight; ends the stream after the final event.
  void pump() {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (writing_ || finished_) return;
    if (cancelled_) return finish_locked({grpc::StatusCode::CANCELLED, "the watcher went away"});
    if (queue_.empty()) {
      const bool stopping = service_.stopping();
      std::vector<JobEvent> batch;
      more_ = wait_events(watch_->record(), next_, batch, std::chrono::steady_clock::now());
      for (const JobEvent& e : batch) {
        queue_.push_back(to_proto(e, job_id_));
        next_ = e.sequence + 1;
      }
      if (queue_.empty()) {
        if (!more_) return finish_locked(grpc::Status::OK);
        // Shutting down with the job not ended (the daemon waits for jobs first, so rarely).
        if (stopping) return finish_locked({grpc::StatusCode::UNAVAILABLE, "the server is shutting down"});
        return;  // caught up: the next event wakes it
      }
    }
    current_ = std::move(queue_.front());
    queue_.pop_front();
    writing_ = true;
    // More already queued: let gRPC gather them into fewer socket writes.
    grpc::WriteOptions options;
    if (!queue_.empty()) options.set_buffer_hint();
    StartWrite(&current_, options);
  }
  void finish_locked(const grpc::Status& status) {
    if (finished_) return;
    finished_ = true;
    Finish(status);
  }

  friend class CorrespondenceService;
  CorrespondenceService& service_;
  std::atomic<bool> scheduled_{false};  // waiting in the service's pump queue
  std::unique_ptr<JobWatch> watch_;
  const std::string job_id_;
  std::shared_ptr<Waker> waker_;
  std::mutex mutex_;  // guards everything below; taken before the job's lock, never after it
  std::deque<v1::JobEvent> queue_;
  v1::JobEvent current_;  // the message being written (alive until OnWriteDone)
  std::uint64_t next_ = 1;
  bool more_ = true, writing_ = false, finished_ = false, cancelled_ = false;
};

grpc::ServerWriteReactor<v1::JobEvent>* CorrespondenceService::start_watch(const std::string& job_id,
                                                                          const std::string& owner,
                                                                          std::unique_ptr<JobWatch> watch,
                                                                          std::optional<JobSnapshot> accepted) {
  if (!watch) {
    auto found = jobs_.watch(job_id, owner);
    if (!found) return refused_watch(to_grpc_status(found.error()));
    watch = std::move(*found);
  }
  // A late watcher first gets the current state, then everything since submission. A submitter
  // gets the state its submission was accepted in: asking again costs a database query with the
  // shared queue, and the job's events (which may have begun meanwhile) wait for this stream.
  auto snapshot = accepted ? Result<JobSnapshot>(std::move(*accepted)) : jobs_.get(job_id, owner);
  if (!snapshot) return refused_watch(to_grpc_status(snapshot.error()));
  v1::JobEvent first;
  first.set_job_id(job_id);
  first.set_sequence(0);
  first.set_time_unix(std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count());
  snapshot->result.reset();
  *first.mutable_snapshot() = to_proto(*snapshot);
  return new WatchReactor(*this, std::move(watch), job_id, std::move(first));
}

grpc::ServerWriteReactor<v1::JobEvent>* CorrespondenceService::refused_watch(const grpc::Status& status) {
  // A reactor that only ends the call with the status.
  class Refused final : public grpc::ServerWriteReactor<v1::JobEvent> {
   public:
    explicit Refused(const grpc::Status& s) { Finish(s); }
    void OnDone() override { delete this; }
  };
  return new Refused(observe(status));
}

grpc::ServerWriteReactor<v1::JobEvent>* CorrespondenceService::WatchJob(grpc::CallbackServerContext* context,
                                                                       const v1::WatchJobRequest* request) {
  std::string owner;
  if (grpc::Status s = authenticate(context, &owner); !s.ok()) return refused_watch(s);
  return start_watch(request->job_id(), owner, nullptr);
}

grpc::ServerWriteReactor<v1::JobEvent>* CorrespondenceService::SubmitAndWatch(grpc::CallbackServerContext* context,
                                                                             const v1::SubmitJobRequest* request) {
  std::string owner;
  if (grpc::Status s = authenticate(context, &owner); !s.ok()) return refused_watch(s);
  auto spec = to_job_spec(*request, jobs_.max_samples());
  if (!spec) return refused_watch(to_grpc_status(spec.error()));
  std::unique_ptr<JobWatch> watch;
  auto job = jobs_.submit(std::move(*spec), owner, quota_key(*context, owner), &watch);
  if (!job) return refused_watch(to_grpc_status(job.error()));
  const std::string id = job->id;
  return start_watch(id, owner, std::move(watch), std::move(*job));
}

CorrespondenceService::CorrespondenceService(JobManager& jobs, MeshStore& meshes, UploadSpool& uploads,
                                             std::size_t max_upload_bytes, const TokenTable* tokens,
                                             ServerMetrics* metrics)
    : jobs_(jobs), meshes_(meshes), uploads_(uploads), max_upload_bytes_(max_upload_bytes), tokens_(tokens),
      metrics_(metrics) {
  pump_thread_ = std::thread([this] { pump_loop(); });
}

CorrespondenceService::~CorrespondenceService() {
  {
    const std::lock_guard<std::mutex> lock(due_mutex_);
    pump_stopping_ = true;
  }
  due_changed_.notify_all();
  pump_thread_.join();
}

void CorrespondenceService::schedule(WatchReactor* r) {
  {
    const std::lock_guard<std::mutex> lock(due_mutex_);
    due_.push_back(r);
  }
  due_changed_.notify_one();
}

void CorrespondenceService::pump_loop() {
  std::vector<WatchReactor*> batch;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(due_mutex_);
      due_changed_.wait(lock, [this] { return pump_stopping_ || !due_.empty(); });
      if (pump_stopping_) return;
      batch.swap(due_);
    }
    // Under reactors_mutex_: a stream in the batch cannot end (OnDone) while it is pumped.
    const std::lock_guard<std::mutex> lock(reactors_mutex_);
    for (WatchReactor* r : batch) {
      if (!reactors_.count(r)) continue;
      r->scheduled_.store(false);
      r->pump();
    }
    batch.clear();
  }
}

void CorrespondenceService::add_reactor(WatchReactor* r) {
  const std::lock_guard<std::mutex> lock(reactors_mutex_);
  reactors_.insert(r);
}

void CorrespondenceService::remove_reactor(WatchReactor* r) {
  const std::lock_guard<std::mutex> lock(reactors_mutex_);
  reactors_.erase(r);
}

void CorrespondenceService::stop_watches() {
  stopping_ = true;
  const std::lock_guard<std::mutex> lock(reactors_mutex_);
  for (WatchReactor* r : reactors_) r->wake();
}

grpc::Status CorrespondenceService::GetJob(grpc::ServerContext* context, const v1::GetJobRequest* request,
                                           v1::Job* response) {
  std::string owner;
  if (grpc::Status s = authenticate(context, &owner); !s.ok()) return observe(s);
  auto job = jobs_.get(request->job_id(), owner);
  if (!job) return observe(to_grpc_status(job.error()));
  *response = to_proto(*job);
  return observe(grpc::Status::OK);
}

grpc::Status CorrespondenceService::ListJobs(grpc::ServerContext* context, const v1::ListJobsRequest* request,
                                             v1::ListJobsResponse* response) {
  std::string owner;
  if (grpc::Status s = authenticate(context, &owner); !s.ok()) return observe(s);
  for (const auto& j : jobs_.list(request->limit(), owner)) *response->add_jobs() = to_proto(j);
  return observe(grpc::Status::OK);
}

grpc::Status CorrespondenceService::CancelJob(grpc::ServerContext* context, const v1::CancelJobRequest* request,
                                              v1::Job* response) {
  std::string owner;
  if (grpc::Status s = authenticate(context, &owner); !s.ok()) return observe(s);
  auto job = jobs_.cancel(request->job_id(), owner);
  if (!job) return observe(to_grpc_status(job.error()));
  *response = to_proto(*job);
  return observe(grpc::Status::OK);
}

grpc::Status CorrespondenceService::GetServerInfo(grpc::ServerContext* context, const v1::GetServerInfoRequest*,
                                                  v1::ServerInfo* response) {
  std::string owner;
  if (grpc::Status s = authenticate(context, &owner); !s.ok()) return observe(s);
  response->set_server_id(jobs_.server_id());
  response->set_version(ISOCORR_VERSION);
  response->set_workers(static_cast<std::uint32_t>(jobs_.workers()));
  response->set_queued(static_cast<std::uint32_t>(jobs_.queued()));
  response->set_running(static_cast<std::uint32_t>(jobs_.running()));
  return observe(grpc::Status::OK);
}

}  // namespace isocorr::server
