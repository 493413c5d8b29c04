#include "isocorr/server/correspondence_service.h"

#include <spdlog/spdlog.h>

#include <cctype>
#include <chrono>
#include <thread>

#include "isocorr/server/job_conversion.h"
#include "isocorr/server/status_mapping.h"

namespace isocorr::server {

grpc::Status CorrespondenceService::authenticate(const grpc::ServerContext* context, std::string* owner) const {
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
  auto put = meshes_.put(bytes, *format, name, owner);
  if (!put) return observe(to_grpc_status(put.error()));
  if (metrics_) metrics_->uploaded(bytes.size());
  response->set_mesh_id(put->first.id);
  response->set_size_bytes(put->first.size_bytes);
  response->set_vertices(static_cast<std::uint32_t>(put->first.vertices));
  response->set_faces(static_cast<std::uint32_t>(put->first.faces));
  response->set_already_stored(put->second);
  return observe(grpc::Status::OK);
}

std::string CorrespondenceService::quota_key(const grpc::ServerContext& context, const std::string& owner) {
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

grpc::Status CorrespondenceService::stream_events(grpc::ServerContext* context, const std::string& job_id,
                                                  const std::string& owner, grpc::ServerWriter<v1::JobEvent>* writer,
                                                  std::unique_ptr<JobWatch> watch) {
  if (!watch) {
    auto found = jobs_.watch(job_id, owner);
    if (!found) return to_grpc_status(found.error());
    watch = std::move(*found);
  }
  // A late watcher first gets the current state, then everything since submission.
  auto snapshot = jobs_.get(job_id, owner);
  if (!snapshot) return to_grpc_status(snapshot.error());
  v1::JobEvent first;
  first.set_job_id(job_id);
  first.set_sequence(0);
  first.set_time_unix(std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count());
  snapshot->result.reset();
  *first.mutable_snapshot() = to_proto(*snapshot);
  if (!writer->Write(first)) return {grpc::StatusCode::CANCELLED, "the watcher went away"};
  std::uint64_t next = 1;
  std::vector<JobEvent> batch;
  // Events are sent in batches at most every kCoalesce: a GA generation can take a millisecond,
  // and waking this thread and writing one message per generation would slow the job down on
  // a busy machine; a few milliseconds of delay are far below what a person or pipeline sees.
  constexpr auto kCoalesce = std::chrono::milliseconds(10);
  for (;;) {
    if (context->IsCancelled()) return {grpc::StatusCode::CANCELLED, "the watcher went away"};
    // Shutting down: the jobs have ended by now (the daemon stops watches only after its workers
    // are idle), so what is left of the log, the final event included, is sent before the stream
    // ends; only a job that somehow did not end leaves its watcher with UNAVAILABLE.
    const bool last_round = stopping_;
    batch.clear();
    const bool more = jobs_.wait_events(watch->record(), next, batch,
                                        std::chrono::steady_clock::now() +
                                            (last_round ? std::chrono::milliseconds(0) : std::chrono::milliseconds(200)));
    for (std::size_t i = 0; i < batch.size(); ++i) {
      grpc::WriteOptions options;
      if (i + 1 < batch.size()) options.set_buffer_hint();
      if (!writer->Write(to_proto(batch[i], job_id), options)) {
        return {grpc::StatusCode::CANCELLED, "the watcher went away"};
      }
      next = batch[i].sequence + 1;
    }
    if (!more) return grpc::Status::OK;
    if (last_round) return {grpc::StatusCode::UNAVAILABLE, "the server is shutting down"};
    if (!batch.empty()) std::this_thread::sleep_for(kCoalesce);
  }
}

grpc::Status CorrespondenceService::WatchJob(grpc::ServerContext* context, const v1::WatchJobRequest* request,
                                             grpc::ServerWriter<v1::JobEvent>* writer) {
  std::string owner;
  if (grpc::Status s = authenticate(context, &owner); !s.ok()) return observe(s);
  return observe(stream_events(context, request->job_id(), owner, writer));
}

grpc::Status CorrespondenceService::SubmitAndWatch(grpc::ServerContext* context, const v1::SubmitJobRequest* request,
                                                   grpc::ServerWriter<v1::JobEvent>* writer) {
  std::string owner;
  if (grpc::Status s = authenticate(context, &owner); !s.ok()) return observe(s);
  auto spec = to_job_spec(*request, jobs_.max_samples());
  if (!spec) return observe(to_grpc_status(spec.error()));
  std::unique_ptr<JobWatch> watch;
  auto job = jobs_.submit(std::move(*spec), owner, quota_key(*context, owner), &watch);
  if (!job) return observe(to_grpc_status(job.error()));
  return observe(stream_events(context, job->id, owner, writer, std::move(watch)));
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
