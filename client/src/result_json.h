// JSON forms of results, shared by `match --json` and `eval`.
#pragma once

#include <nlohmann/json.hpp>

#include "isocorr/correspondence.h"
#include "isocorr/evaluation.h"
#include "isocorr/mesh.h"

namespace isocorr::cli {

nlohmann::json to_json(const MeshReport& report);
nlohmann::json to_json(const MatchResult& result);
// Scalars plus the error-fraction curve; per-match arrays only when `per_match`.
nlohmann::json to_json(const MapEvaluation& evaluation, bool per_match);

}  // namespace isocorr::cli
