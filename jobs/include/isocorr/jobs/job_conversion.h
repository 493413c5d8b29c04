// The protocol's messages and the job layer's plain types (job.h), converted at the edges that
// speak the protocol: the gRPC service and the job database (whose rows are protobuf bytes).
// Options and results: isocorr/options_conversion.h and isocorr/result_conversion.h, shared with
// the client. Protobuf messages only, no gRPC.
#pragma once

#include "isocorr/matching/match_options.h"
#include "isocorr/mesh/mesh_io.h"
#include "isocorr/result_conversion.h"
#include "isocorr/jobs/job.h"
#include "isocorr/util/progress.h"
#include "isocorr/v1/correspondence.pb.h"

namespace isocorr::jobs {

namespace v1 = ::isocorr::v1;

// A submission as the job layer takes it: options converted by to_match_options
// (options_conversion.h: MatchOptions{}'s defaults where none is given), then the server's own
// rules — samples at most `max_samples` (kResourceExhausted above), deadline_seconds a
// non-negative number, one thread per job, validate_options' ranges, no dense map of landmarks —
// and each side's kind present and an inline mesh's format known; kInvalidArgument naming the
// field or the side otherwise.
// Mesh ids and matrices are checked by the JobManager (they need the stores). O(size).
Result<JobSpec> to_job_spec(const v1::SubmitJobRequest& request, std::size_t max_samples);
// The inverse, for the job database (inline meshes are stored by then: mesh ids). O(size).
v1::SubmitJobRequest to_proto(const JobSpec& spec);

// A job's error code as stored rows and the protocol's Job.error hold it: gRPC's status code
// numbers (kIo and kInternal: 13), from a plain table, so that the stores need no gRPC. The
// inverse gives kInternal for any other number. O(1).
int to_stored_error_code(ErrorCode code);
ErrorCode from_stored_error_code(int stored);

v1::JobState to_proto(JobState state);
JobState from_proto(v1::JobState state);
v1::Job to_proto(const JobSnapshot& job);
// With the spec read back from its request; kInvalidArgument for a state that is not a job's (a
// damaged row).
Result<JobSnapshot> from_proto(const v1::Job& job, std::shared_ptr<const JobSpec> spec);
v1::JobEvent to_proto(const JobEvent& event, const std::string& job_id);
// The inverse, for events read back from a shared job database; a finished event's job takes
// `spec`. kInvalidArgument for a snapshot event (never stored) or an empty one. O(size).
Result<JobEvent> from_proto(const v1::JobEvent& event, std::shared_ptr<const JobSpec> spec);

Result<MeshFormat> to_mesh_format(v1::MeshFormat format);
v1::MeshFormat to_proto(MeshFormat format);
v1::Phase to_proto(Phase phase);
Phase from_proto(v1::Phase phase);  // kLoading for an unknown value

}  // namespace isocorr::jobs
