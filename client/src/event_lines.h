// Progress for scripts: one JSON object per job event, one per line on stdout, flushed as it
// arrives (`watch --events`, `match --server --events`, `submit --watch --events`). The last line
// is the result summary. Field names are stable; numbers unknown to the server are null.
#pragma once

#include <nlohmann/json.hpp>

#include "isocorr/v1/correspondence.pb.h"

namespace isocorr::cli {

// {"event": "snapshot"|"queued"|"phase_started"|"phase_finished"|"generation"|"adaptive_sweep"|
//  "bijection_chosen"|"finished", "job_id", "sequence", "time_unix", ...the event's fields}.
nlohmann::json event_line(const v1::JobEvent& event);
// {"event": "result", "job_id", "state", and for a success "D_iso", "seed", "samples",
//  "generations", "matches", "warnings"; for a failure "error": {"code", "message"}}.
nlohmann::json result_line(const v1::Job& job);
// "queued", "running", "succeeded", "failed", "cancelled" ("unknown" otherwise): what the CLI
// prints and the JSON lines carry. O(1).
const char* state_text(v1::JobState state);
// Writes `line` and a newline to stdout and flushes it.
void print_line(const nlohmann::json& line);

}  // namespace isocorr::cli
