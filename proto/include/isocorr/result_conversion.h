// The service's JobResult and core's MatchResult, converted both ways in one place. Every field
// of one has its counterpart in the other (tests/server/result_conversion_test.cpp checks that
// no proto field is left unset), so a result read back from a daemon is the result it computed.
#pragma once

#include "isocorr/matching/match_result.h"
#include "isocorr/v1/correspondence.pb.h"

namespace isocorr {

// Every field; unknown numbers keep the proto's conventions (-1 for orientation_score and
// runner_up_gap, NaN inside finalists). O(size).
v1::JobResult to_proto(const MatchResult& result);
// The inverse of to_proto. A result of an older daemon lacks some fields: they come back at their
// defaults, or derived where the old fields tell (orientation_used, adaptive). O(size).
MatchResult from_proto(const v1::JobResult& result);

}  // namespace isocorr
