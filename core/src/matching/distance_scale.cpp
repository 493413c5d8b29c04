#include "isocorr/matching/distance_scale.h"

#include <cmath>
#include <cstdio>

namespace isocorr {

bool parse_distance_scale(const std::string& name, DistanceScale& out) {
  if (name == "area") {
    out = DistanceScale::kArea;
  } else if (name == "diameter") {
    out = DistanceScale::kDiameter;

  } else {
    return false;
  }
  return true;
}

const char* distance_scale_name(DistanceScale scale) {
  switch (scale) {
    case DistanceScale::kArea: return "area";
    case DistanceScale::kUnits: return "units";
    case DistanceScale::kDiameter: return "diameter";
  }
  return "diameter";
}

double area_scale_ratio(double source_area, double source_diameter, double target_area, double target_diameter) {
  return std::sqrt(target_area / source_area) * source_diameter / target_diameter;
}

ScaleChoice choose_distance_scale(DistanceScale scale, double source_area, double source_diameter,
                                  double target_area, double target_diameter) {
  ScaleChoice choice;
  if (scale == DistanceScale::kDiameter) return choice;
  if (scale == DistanceScale::kUnits) {
    if (source_diameter > 0 && target_diameter > 0 && std::isfinite(source_diameter / target_diameter)) {
      choice.ratio = source_diameter / target_diameter;
      choice.used = DistanceScale::kUnits;
    } else {
      choice.fell_back = true;
      choice.warning = "distances compared by each shape's diameter: a diameter is not positive";
    }
    return choice;
  }
  const bool usable = std::isfinite(source_area) && std::isfinite(target_area) && std::isfinite(source_diameter) &&
                      std::isfinite(target_diameter) && source_area > 0 && target_area > 0 &&
                      source_diameter > 0 && target_diameter > 0;
  if (!usable) {
    choice.fell_back = true;
    choice.warning = "distances compared by each shape's diameter: a surface area or diameter is not positive";
    return choice;
  }
  const double ratio = area_scale_ratio(source_area, source_diameter, target_area, target_diameter);
  if (ratio > kAreaScaleLimit || ratio < 1.0 / kAreaScaleLimit) {
    char text[200];
    std::snprintf(text, sizeof text,
                  "distances compared by each shape's diameter: by surface area the shapes' scales differ "
                  "by a factor of %.2f (is one of them partial?)",
                  ratio);
    choice.fell_back = true;
    choice.warning = text;
    return choice;
  }
  choice.ratio = ratio;
  choice.used = DistanceScale::kArea;
  return choice;
}

ScaleChoice choose_partial_scale(double source_area, double source_diameter, double target_area,
                                 double target_diameter, double part_area_ratio) {
  if (part_area_ratio >= kPartAreaMin && part_area_ratio <= kAreaScaleLimit) {
    return choose_distance_scale(DistanceScale::kUnits, source_area, source_diameter, target_area, target_diameter);
  }
  ScaleChoice choice = choose_distance_scale(DistanceScale::kArea, source_area, source_diameter, target_area, target_diameter);
  char text[200];
  std::snprintf(text, sizeof text,
                "the part has %.3g of the whole's area in mesh units: not the same units, so %s", part_area_ratio,
                choice.fell_back ? "each shape is normalised by its own diameter" : "distances are compared by area");
  choice.fell_back = true;
  choice.warning = text;
  return choice;
}

}  // namespace isocorr
