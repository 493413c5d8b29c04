#include "isocorr/server/job_conversion.h"

#include <cmath>

namespace isocorr::server {

Result<MatchOptions> to_match_options(const v1::JobOptions& o, std::size_t max_samples) {
  MatchOptions m;
  m.samples = o.samples() == 0 ? 100 : o.samples();
  if (m.samples > max_samples) {
    return Error{ErrorCode::kResourceExhausted, "samples " + std::to_string(m.samples) +
                                                    " is above the server's limit of " + std::to_string(max_samples)};
  }
  m.seed = o.seed() == 0 ? 1 : o.seed();
  m.adaptive = o.has_adaptive_sampling() ? o.adaptive_sampling() : true;
  m.ga.max_generations = o.max_generations() == 0 ? 1000 : o.max_generations();
  m.landmarks_only = o.landmarks_only();
  if (m.landmarks_only) m.adaptive = false;
  m.outlier_factor = o.outlier_factor();
  switch (o.geodesics()) {
    case v1::GEODESICS_UNSPECIFIED:
    case v1::GEODESICS_HYBRID: m.geodesics = GeodesicMethod::kHybrid; break;
    case v1::GEODESICS_DIJKSTRA: m.geodesics = GeodesicMethod::kDijkstra; break;
    case v1::GEODESICS_HEAT: m.geodesics = GeodesicMethod::kHeat; break;
    default: return invalid_argument("geodesics " + std::to_string(static_cast<int>(o.geodesics())) + " is unknown");
  }
  switch (o.distance_scale()) {
    case v1::DISTANCE_SCALE_UNSPECIFIED:
    case v1::DISTANCE_SCALE_AREA: m.distance_scale = DistanceScale::kArea; break;
    case v1::DISTANCE_SCALE_DIAMETER: m.distance_scale = DistanceScale::kDiameter; break;
    default:
      return invalid_argument("distance_scale " + std::to_string(static_cast<int>(o.distance_scale())) +
                              " is unknown");
  }
  if (!(o.deadline_seconds() >= 0) || !std::isfinite(o.deadline_seconds())) {
    return invalid_argument("deadline_seconds must be a non-negative number");
  }
  m.threads = 1;  // one job per worker; the workers are the parallelism
  if (Status s = validate_options(m); !s) return s.error();
  return m;
}

Result<MeshFormat> to_mesh_format(v1::MeshFormat format) {
  switch (format) {
    case v1::MESH_FORMAT_OFF: return MeshFormat::kOff;
    case v1::MESH_FORMAT_OBJ: return MeshFormat::kObj;
    case v1::MESH_FORMAT_PLY: return MeshFormat::kPly;
    case v1::MESH_FORMAT_STL: return MeshFormat::kStl;
    default: return invalid_argument("mesh format missing or unknown (expected OFF, OBJ, PLY or STL)");
  }
}

v1::Phase to_proto(Phase phase) {
  switch (phase) {
    case Phase::kLoading: return v1::PHASE_LOADING;
    case Phase::kGeodesics: return v1::PHASE_GEODESICS;
    case Phase::kInitialBijection: return v1::PHASE_INITIAL_BIJECTION;
    case Phase::kGeneticAlgorithm: return v1::PHASE_GENETIC_ALGORITHM;
    case Phase::kAdaptiveSampling: return v1::PHASE_ADAPTIVE_SAMPLING;
  }
  return v1::PHASE_UNSPECIFIED;
}

}  // namespace isocorr::server
