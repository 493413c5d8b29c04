// The gRPC face of the daemon: turns calls into JobManager / MeshStore operations and their
// errors into statuses. Runs on gRPC's threads and never does a job's work there.
#pragma once

#include <atomic>

#include "isocorr/v1/correspondence.grpc.pb.h"
#include "isocorr/server/job_manager.h"
#include "isocorr/server/mesh_store.h"
#include "isocorr/server/server_metrics.h"
#include "isocorr/server/token_table.h"
#include "isocorr/server/upload_spool.h"

namespace isocorr::server {

class CorrespondenceService final : public v1::Correspondence::Service {
 public:
  // `tokens` null: no authentication, one anonymous owner.
  // `metrics` null: nothing counted.
  // Uploads are spooled by `uploads` (bounded in flight, dropped when idle).
  CorrespondenceService(JobManager& jobs, MeshStore& meshes, UploadSpool& uploads, std::size_t max_upload_bytes,
                        const TokenTable* tokens = nullptr, ServerMetrics* metrics = nullptr)
      : jobs_(jobs), meshes_(meshes), uploads_(uploads), max_upload_bytes_(max_upload_bytes), tokens_(tokens),
        metrics_(metrics) {}

  grpc::Status UploadMesh(grpc::ServerContext* context, grpc::ServerReader<v1::UploadMeshRequest>* reader,
                          v1::MeshRef* response) override;
  grpc::Status SubmitJob(grpc::ServerContext* context, const v1::SubmitJobRequest* request, v1::Job* response) override;
  grpc::Status WatchJob(grpc::ServerContext* context, const v1::WatchJobRequest* request,
                        grpc::ServerWriter<v1::JobEvent>* writer) override;
  grpc::Status SubmitAndWatch(grpc::ServerContext* context, const v1::SubmitJobRequest* request,
                              grpc::ServerWriter<v1::JobEvent>* writer) override;
  grpc::Status GetJob(grpc::ServerContext* context, const v1::GetJobRequest* request, v1::Job* response) override;
  grpc::Status ListJobs(grpc::ServerContext* context, const v1::ListJobsRequest* request,
                        v1::ListJobsResponse* response) override;
  grpc::Status CancelJob(grpc::ServerContext* context, const v1::CancelJobRequest* request, v1::Job* response) override;
  grpc::Status GetServerInfo(grpc::ServerContext* context, const v1::GetServerInfoRequest* request,
                             v1::ServerInfo* response) override;

  // Ends every watch stream soon (shutdown).
  void stop_watches() { stopping_ = true; }

 private:
  // `watch`: the job's watch when the caller has one (SubmitAndWatch), else one is taken here.
  grpc::Status stream_events(grpc::ServerContext* context, const std::string& job_id, const std::string& owner,
                             grpc::ServerWriter<v1::JobEvent>* writer, std::unique_ptr<JobWatch> watch = nullptr);
  // The calling client's name, or UNAUTHENTICATED.
  grpc::Status authenticate(const grpc::ServerContext* context, std::string* owner) const;
  // Whom a submission counts against for the per-client job limit: the authenticated client,
  // else the peer's host (its port differs per connection).
  static std::string quota_key(const grpc::ServerContext& context, const std::string& owner);
  // Counts a refusal (any error but CANCELLED) and returns the status.
  grpc::Status observe(grpc::Status status) const;
  JobManager& jobs_;
  MeshStore& meshes_;
  UploadSpool& uploads_;
  std::size_t max_upload_bytes_;
  const TokenTable* tokens_;
  ServerMetrics* metrics_;
  std::atomic<bool> stopping_{false};
};

}  // namespace isocorr::server
