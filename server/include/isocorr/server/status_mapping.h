// One place where core errors become gRPC statuses.
#pragma once

#include <grpcpp/support/status.h>

#include "isocorr/util/status.h"

namespace isocorr::server {

// kInvalidArgument -> INVALID_ARGUMENT, kNotFound -> NOT_FOUND, kResourceExhausted ->
// RESOURCE_EXHAUSTED, kCancelled -> CANCELLED, kDeadlineExceeded -> DEADLINE_EXCEEDED,
// kUnavailable -> UNAVAILABLE, kIo and kInternal -> INTERNAL; the message is kept.
grpc::StatusCode to_grpc_code(ErrorCode code);
// The inverse where it exists (a stored job's error code); others are kInternal.
ErrorCode from_grpc_code(int code);
grpc::Status to_grpc_status(const Error& error);

}  // namespace isocorr::server
