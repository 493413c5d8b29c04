// The scale at which two shapes' geodesic distances are compared.
//
// The paper normalises each shape by its own maximum geodesic distance. On real pairs that
// maximum changes with the pose more than distances do elsewhere (a limb stretched at its tip,
// a tail that bends), and the matching then shifts whole regions to make up for a few percent
// of scale. Surface area is far less pose-dependent, so distances are compared in units of
// sqrt(area) (the measurements: bench/distance_scale.py and docs/algorithm.md).
#pragma once

#include <string>

namespace isocorr {

enum class DistanceScale {
  kDiameter,  // each shape by its own reference diameter (the paper)
  kArea,      // the target's distances rescaled so that both surfaces have the same area
  kUnits,     // both shapes by the source's diameter: distances compared in mesh units (a part
              // and its whole, assumed to be in the same units; chosen by partial matching)
};

// Parses "area" / "diameter" (kUnits is chosen by partial matching, not asked); false otherwise.
bool parse_distance_scale(const std::string& name, DistanceScale& out);
const char* distance_scale_name(DistanceScale scale);

// Beyond this factor between the two shapes' scales (either way) the areas are not trusted:
// one surface is likely partial, or a scan has large extra parts.
inline constexpr double kAreaScaleLimit = 1.25;

struct ScaleChoice {
  // Target distances normalised by the target's own diameter are divided by `ratio` before
  // they are compared with the source's (1: the paper's normalisation).
  double ratio = 1.0;
  DistanceScale used = DistanceScale::kDiameter;  // kArea only when asked and not fallen back
  // The scale asked (kArea), or mesh units for a part, could not be used: beyond
  // kAreaScaleLimit, a part in other units, a non-positive area or diameter. `warning` says
  // what was used instead.
  bool fell_back = false;
  std::string warning;     // one sentence when fell_back
};

// sqrt(target_area / source_area) x source_diameter / target_diameter: the factor that makes
// the target's normaliser source_diameter x sqrt(target_area / source_area). Areas in squared
// mesh units, diameters in mesh units, all > 0 (not checked). O(1).
double area_scale_ratio(double source_area, double source_diameter, double target_area, double target_diameter);

// kArea: ratio = area_scale_ratio(...); all four must be finite and > 0 (else ratio 1,
// fell_back). When the ratio lies beyond kAreaScaleLimit the paper's normalisation is kept and
// `warning` says so. kDiameter: ratio 1. O(1).
ScaleChoice choose_distance_scale(DistanceScale scale, double source_area, double source_diameter,
                                  double target_area, double target_diameter);

// The scale of a part and its whole (kUnits): ratio = source_diameter / target_diameter, so that
// target distances are divided by the source's diameter too. The units are trusted when the
// part's area is between kPartAreaMin and 1.25 of the whole's (a part in other units, mm
// against m, lies far outside); otherwise the area scale is tried as choose_distance_scale
// does, with a warning. `part_area_ratio` = part area / whole area. O(1).
inline constexpr double kPartAreaMin = 0.05;
ScaleChoice choose_partial_scale(double source_area, double source_diameter, double target_area,
                                 double target_diameter, double part_area_ratio);

}  // namespace isocorr
