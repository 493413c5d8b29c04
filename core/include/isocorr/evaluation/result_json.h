// The JSON form of results: `match --json` (local and through a server alike) and `eval`. The
// one writer of the result's JSON schema; field names are stable (scripts read them).
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "isocorr/evaluation/evaluation.h"
#include "isocorr/matching/match_result.h"
#include "isocorr/mesh/mesh.h"
#include "isocorr/util/status.h"

namespace isocorr {

nlohmann::json to_json(const MeshReport& report);
// Every field of the result; non-finite numbers (unknown) are null. The shapes are "source" and
// "target" objects (their report and diameter) that callers add paths and ids to. O(size).
nlohmann::json to_json(const MatchResult& result);
// Scalars plus the error-fraction curve; per-match arrays only when `per_match`.
nlohmann::json to_json(const MapEvaluation& evaluation, bool per_match);

// Writes `j` to `path`, indented by two, with a final newline. Fails with kIo ("PATH: cannot
// write") when the file cannot be written.
Status write_json_file(const std::string& path, const nlohmann::json& j);

}  // namespace isocorr
