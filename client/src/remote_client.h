// Talking to isocorrd: uploads, jobs and their event streams, with gRPC statuses turned into
// core errors in one place (and so into the CLI's exit codes).
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <grpcpp/grpcpp.h>

#include "isocorr/correspondence.h"
#include "isocorr/progress.h"
#include "isocorr/status.h"
#include "isocorr/v1/correspondence.grpc.pb.h"

namespace isocorr::cli {

namespace v1 = ::isocorr::v1;

// INVALID_ARGUMENT -> kInvalidArgument, NOT_FOUND -> kNotFound, RESOURCE_EXHAUSTED ->
// kResourceExhausted, CANCELLED -> kCancelled, DEADLINE_EXCEEDED -> kDeadlineExceeded,
// UNAVAILABLE -> kIo ("cannot reach the server"), anything else kInternal; the message keeps
// the server's words.
Error to_error(const grpc::Status& status, const std::string& server);

// How to reach the server: plain, TLS (server verified against a CA, optionally with a client
// certificate), and the token sent with every call.
struct Connection {
  std::string address;
  std::string token;                   // "" : none
  std::string tls_ca, tls_cert, tls_key;  // PEM file paths; tls_ca turns TLS on
};

// The connection the command line asks for: --server, --token (or ISOCORR_TOKEN), --tls-ca,
// --tls-cert, --tls-key on the top-level app.
Result<Connection> connection_from(CLI::App& app);

class RemoteClient {
 public:
  explicit RemoteClient(const std::string& address);
  explicit RemoteClient(const Connection& connection);

  // Streams a mesh file (format from its extension) in 1 MiB chunks.
  Result<v1::MeshRef> upload(const std::string& path);
  Result<v1::Job> submit(const v1::SubmitJobRequest& request);
  // Calls on_event for every event until the job ends; returns the final job.
  Result<v1::Job> watch(const std::string& job_id, const std::function<void(const v1::JobEvent&)>& on_event);
  Result<v1::Job> get(const std::string& job_id);
  Result<std::vector<v1::Job>> list(unsigned limit);
  Result<v1::Job> cancel(const std::string& job_id);
  // Asks the standard grpc.health.v1 service (overall status, service ""); true when SERVING.
  Result<bool> healthy(double timeout_seconds);

 private:
  void authorize(grpc::ClientContext& ctx) const;
  std::string address_, token_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::Correspondence::Stub> stub_;
};

// A job's result in core's form, for the writers `isocorr match` uses.
MatchResult to_match_result(const v1::JobResult& result);

// Replays a job event on a progress sink (the terminal line of in-process runs).
void show_job_event(ProgressSink& sink, const v1::JobEvent& event);

// The job's final error (FAILED or CANCELLED) as a core error.
Error job_error(const v1::Job& job);

}  // namespace isocorr::cli
