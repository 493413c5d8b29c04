// The protocol's messages and the job layer's plain types (job.h), converted at the edges that
// speak the protocol: the gRPC service and the job database (whose rows are protobuf bytes).
// Results: isocorr/result_conversion.h, shared with the client.
#pragma once

#include "isocorr/matching/match_options.h"
#include "isocorr/mesh/mesh_io.h"
#include "isocorr/result_conversion.h"
#include "isocorr/server/job.h"
#include "isocorr/util/progress.h"
#include "isocorr/v1/correspondence.pb.h"

namespace isocorr::server {

namespace v1 = ::isocorr::v1;

// Job options with the service's defaults filled in (samples 100, seed 1, adaptive on,
// 1000 generations), checked by validate_options and the server's sample limit
// (kResourceExhausted above it), deadline_seconds a non-negative number.
Result<MatchOptions> to_match_options(const v1::JobOptions& options, std::size_t max_samples);

// A submission as the job layer takes it: options checked (to_match_options), each side's kind
// present and an inline mesh's format known; kInvalidArgument naming the side otherwise.
// Mesh ids and matrices are checked by the JobManager (they need the stores). O(size).
Result<JobSpec> to_job_spec(const v1::SubmitJobRequest& request, std::size_t max_samples);
// The inverse, for the job database (inline meshes are stored by then: mesh ids). O(size).
v1::SubmitJobRequest to_proto(const JobSpec& spec);

v1::JobState to_proto(JobState state);
JobState from_proto(v1::JobState state);
v1::Job to_proto(const JobSnapshot& job);
// With the spec read back from its request; kInvalidArgument for a state that is not a job's (a
// damaged row).
Result<JobSnapshot> from_proto(const v1::Job& job, std::shared_ptr<const JobSpec> spec);
v1::JobEvent to_proto(const JobEvent& event, const std::string& job_id);

Result<MeshFormat> to_mesh_format(v1::MeshFormat format);
v1::MeshFormat to_proto(MeshFormat format);
v1::Phase to_proto(Phase phase);

}  // namespace isocorr::server
