// The gRPC face of the daemon, a thin edge over the job layer (isocorr::jobs): turns calls into
// JobManager / MeshStore operations and their errors into statuses. Runs on gRPC's threads and never does a job's work there.
#pragma once

#include <condition_variable>
#include <mutex>
#include <optional>
#include <set>
#include <thread>
#include <vector>

#include <atomic>

#include "isocorr/v1/correspondence.grpc.pb.h"
#include "isocorr/jobs/job_manager.h"
#include "isocorr/jobs/mesh_store.h"
#include "isocorr/server/server_metrics.h"
#include "isocorr/server/token_table.h"
#include "isocorr/server/upload_spool.h"

namespace isocorr::server {

class WatchReactor;

// WatchJob and SubmitAndWatch run on gRPC's callback API (a reactor per stream, woken by the
// job's events: no thread per watcher); the unary calls and uploads on the synchronous one.
using CorrespondenceServiceBase = v1::Correspondence::WithCallbackMethod_WatchJob<
    v1::Correspondence::WithCallbackMethod_SubmitAndWatch<v1::Correspondence::Service>>;

class CorrespondenceService final : public CorrespondenceServiceBase {
 public:
  // `tokens` null: no authentication, one anonymous owner.
  // `metrics` null: nothing counted.
  // Uploads are spooled by `uploads` (bounded in flight, dropped when idle).
  CorrespondenceService(jobs::JobManager& jobs, jobs::MeshStore& meshes, UploadSpool& uploads, std::size_t max_upload_bytes,
                        const TokenTable* tokens = nullptr, ServerMetrics* metrics = nullptr);
  ~CorrespondenceService() override;

  grpc::Status UploadMesh(grpc::ServerContext* context, grpc::ServerReader<v1::UploadMeshRequest>* reader,
                          v1::MeshRef* response) override;
  grpc::Status SubmitJob(grpc::ServerContext* context, const v1::SubmitJobRequest* request, v1::Job* response) override;
  grpc::ServerWriteReactor<v1::JobEvent>* WatchJob(grpc::CallbackServerContext* context,
                                                  const v1::WatchJobRequest* request) override;
  grpc::ServerWriteReactor<v1::JobEvent>* SubmitAndWatch(grpc::CallbackServerContext* context,
                                                        const v1::SubmitJobRequest* request) override;
  grpc::Status GetJob(grpc::ServerContext* context, const v1::GetJobRequest* request, v1::Job* response) override;
  grpc::Status ListJobs(grpc::ServerContext* context, const v1::ListJobsRequest* request,
                        v1::ListJobsResponse* response) override;
  grpc::Status CancelJob(grpc::ServerContext* context, const v1::CancelJobRequest* request, v1::Job* response) override;
  grpc::Status GetServerInfo(grpc::ServerContext* context, const v1::GetServerInfoRequest* request,
                             v1::ServerInfo* response) override;

  // Ends every watch stream once it has written what is left of its job's log (shutdown: call
  // after the jobs have ended, so that every watcher gets the final event).
  void stop_watches();
  bool stopping() const { return stopping_; }

 private:
  friend class WatchReactor;
  // The stream of a job's events. `watch`: the job's watch when the caller has one
  // (SubmitAndWatch), else one is taken here; `accepted`: the state submit returned, the first
  // event's (else it is read with get(), a database query in the shared queue).
  grpc::ServerWriteReactor<v1::JobEvent>* start_watch(const std::string& job_id, const std::string& owner,
                                                      std::unique_ptr<jobs::JobWatch> watch,
                                                      std::optional<jobs::JobSnapshot> accepted = std::nullopt);
  // A stream that only ends with `status` (counted by observe).
  grpc::ServerWriteReactor<v1::JobEvent>* refused_watch(const grpc::Status& status);
  void add_reactor(WatchReactor* reactor);
  // Queues a stream for the pump thread, which starts its next write (woken by job events).
  void schedule(WatchReactor* reactor);
  void pump_loop();
  void remove_reactor(WatchReactor* reactor);
  // The calling client's name, or UNAUTHENTICATED.
  grpc::Status authenticate(const grpc::ServerContextBase* context, std::string* owner) const;
  // Whom a submission counts against for the per-client job limit: the authenticated client,
  // else the peer's host (its port differs per connection).
  static std::string quota_key(const grpc::ServerContextBase& context, const std::string& owner);
  // Counts a refusal (any error but CANCELLED) and returns the status.
  grpc::Status observe(grpc::Status status) const;
  jobs::JobManager& jobs_;
  jobs::MeshStore& meshes_;
  UploadSpool& uploads_;
  std::size_t max_upload_bytes_;
  const TokenTable* tokens_;
  ServerMetrics* metrics_;
  std::atomic<bool> stopping_{false};
  std::mutex reactors_mutex_;           // guards reactors_
  std::set<WatchReactor*> reactors_;    // the watch streams open now
  std::mutex due_mutex_;                // guards due_ and pump_stopping_
  std::condition_variable due_changed_;
  std::vector<WatchReactor*> due_;      // streams with new events to write
  bool pump_stopping_ = false;
  std::thread pump_thread_;             // the one thread that starts writes for job events
};

}  // namespace isocorr::server
