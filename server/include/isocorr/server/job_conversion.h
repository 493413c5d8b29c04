// Conversions between the service's messages and core's types.
#pragma once

#include "isocorr/matching/correspondence.h"
#include "isocorr/mesh/mesh_io.h"
#include "isocorr/util/progress.h"
#include "isocorr/result_conversion.h"
#include "isocorr/v1/correspondence.pb.h"

namespace isocorr::server {

namespace v1 = ::isocorr::v1;

// Job options with the service's defaults filled in (samples 100, seed 1, adaptive on,
// 1000 generations), checked by validate_options and the server's sample limit.
Result<MatchOptions> to_match_options(const v1::JobOptions& options, std::size_t max_samples);

Result<MeshFormat> to_mesh_format(v1::MeshFormat format);
v1::Phase to_proto(Phase phase);
// (Results: isocorr/result_conversion.h, shared with the client.)

}  // namespace isocorr::server
