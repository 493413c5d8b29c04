#include "isocorr/matching/partiality.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "isocorr/util/vec3.h"

namespace isocorr {

SurfaceOpenness surface_openness(const TriangleMesh& mesh, const EdgeGraph& graph) {
  SurfaceOpenness out;
  for (const Triangle& t : mesh.triangles) {
    if (!graph.in_largest_component(t[0])) continue;
    const Vec3 n = cross(sub(mesh.positions[t[1]], mesh.positions[t[0]]), sub(mesh.positions[t[2]], mesh.positions[t[0]]));
    out.area += 0.5 * std::sqrt(dot(n, n));
  }
  for (const auto& [a, b] : graph.boundary_edges()) {
    if (!graph.in_largest_component(a)) continue;
    const Vec3 d = sub(mesh.positions[a], mesh.positions[b]);
    out.boundary_length += std::sqrt(dot(d, d));
    out.boundary_vertices.push_back(a);
    out.boundary_vertices.push_back(b);
  }
  std::sort(out.boundary_vertices.begin(), out.boundary_vertices.end());
  out.boundary_vertices.erase(std::unique(out.boundary_vertices.begin(), out.boundary_vertices.end()),
                              out.boundary_vertices.end());
  out.openness = out.area > 0 ? out.boundary_length / std::sqrt(out.area) : 0.0;
  return out;
}

bool parse_partial_mode(const std::string& name, PartialMode& out) {
  if (name == "auto") {
    out = PartialMode::kAuto;
  } else if (name == "on") {
    out = PartialMode::kOn;
  } else if (name == "off") {
    out = PartialMode::kOff;
  } else {
    return false;
  }
  return true;
}

const char* partial_mode_name(PartialMode mode) {
  switch (mode) {
    case PartialMode::kAuto: return "auto";
    case PartialMode::kOn: return "on";
    case PartialMode::kOff: return "off";
  }
  return "auto";
}

const char* part_side_name(PartSide side) {
  switch (side) {
    case PartSide::kNone: return "none";
    case PartSide::kSource: return "source";
    case PartSide::kTarget: return "target";
  }
  return "none";
}

Partiality detect_partiality(const SurfaceOpenness& source, const SurfaceOpenness& target, PartialMode mode) {
  Partiality p;
  p.source_openness = source.openness;
  p.target_openness = target.openness;
  p.area_ratio = source.area > 0 && target.area > 0 ? source.area / target.area : 1.0;
  const bool source_open = source.openness >= kOpenSurface, target_open = target.openness >= kOpenSurface;
  // The more open shape is the part; on a tie the smaller one.
  const bool source_more = source.openness != target.openness ? source.openness > target.openness
                                                              : source.area < target.area;
  char text[240];
  auto describe = [&](PartSide side, const char* why) {
    p.part = side;
    if (side != PartSide::kNone) {
      const SurfaceOpenness& part = side == PartSide::kSource ? source : target;
      const SurfaceOpenness& whole = side == PartSide::kSource ? target : source;
      p.area_ratio = whole.area > 0 ? part.area / whole.area : 1.0;
    }
    std::snprintf(text, sizeof text, "%s (boundary / sqrt(area): source %.2f, target %.2f; open above %.2f)", why,
                  source.openness, target.openness, kOpenSurface);
    p.reason = text;
  };
  if (mode == PartialMode::kOff) {
    describe(PartSide::kNone, "partial matching off");
  } else if (mode == PartialMode::kOn) {
    describe(source_more ? PartSide::kSource : PartSide::kTarget,
             source_more ? "partial matching on: the source is the part" : "partial matching on: the target is the part");
  } else if (source_open != target_open) {
    describe(source_open ? PartSide::kSource : PartSide::kTarget,
             source_open ? "the source is open, the target closed: the source is likely a part of the target"
                         : "the target is open, the source closed: the target is likely a part of the source");
  } else if (source_open && target_open) {
    const double smaller = std::min(source.area, target.area), larger = std::max(source.area, target.area);
    if (larger > 0 && smaller < 0.8 * larger) {
      const bool source_smaller = source.area < target.area;
      describe(source_smaller ? PartSide::kSource : PartSide::kTarget,
               source_smaller ? "both shapes are open and the source has under 0.8 of the target's area: the source is the part"
                              : "both shapes are open and the target has under 0.8 of the source's area: the target is the part");
    } else {
      describe(PartSide::kNone, "both shapes are open and of similar area: matched as a complete pair");
    }
  } else {
    describe(PartSide::kNone, "both shapes are closed or nearly so");
  }
  return p;
}

namespace {

// The median over matches of the distance to the nearest other match (rows' units); n >= 2.
float median_match_spacing(const GeodesicRows& rows) {
  const std::size_t n = rows.n_rows();
  std::vector<float> spacing(n, kUnreachable);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t l = 0; l < n; ++l) {
      if (l != i) spacing[i] = std::min(spacing[i], rows.row(i)[rows.source(l)]);
    }
  }
  std::nth_element(spacing.begin(), spacing.begin() + static_cast<std::ptrdiff_t>(n / 2), spacing.end());
  return spacing[n / 2];
}

// A whole vertex is uncovered beyond this many median spacings from every match.
constexpr float kUncoveredSpacings = 1.5f;

}  // namespace

std::vector<std::uint32_t> uncovered_samples(const SampleSet& whole, const GeodesicRows& rows) {
  const std::size_t n = rows.n_rows();
  std::vector<std::uint32_t> out;
  if (n < 2) return out;
  const float radius = kUncoveredSpacings * median_match_spacing(rows);
  for (std::uint32_t v : whole.vertices()) {
    float nearest = kUnreachable;
    for (std::size_t i = 0; i < n; ++i) nearest = std::min(nearest, rows.row(i)[v]);
    if (nearest > radius) out.push_back(v);
  }
  return out;
}

InteriorGaps interior_gaps(const GeodesicRows& rows, std::span<const std::uint8_t> interior) {
  const std::size_t n = rows.n_rows(), v_count = rows.n_vertices();
  InteriorGaps out;
  if (n < 2 || interior.size() != n) return out;
  const float spacing = median_match_spacing(rows);
  const float radius = kUncoveredSpacings * spacing, around = 2 * spacing;
  std::vector<float> nearest(v_count, kUnreachable);
  for (std::size_t i = 0; i < n; ++i) {
    const auto row = rows.row(i);
    for (std::size_t v = 0; v < v_count; ++v) nearest[v] = std::min(nearest[v], row[v]);
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!interior[i]) continue;
    ++out.interior;
    const auto row = rows.row(i);
    for (std::size_t v = 0; v < v_count; ++v) {
      if (row[v] < around && nearest[v] > radius) {
        ++out.beside_gaps;
        break;
      }
    }
  }
  return out;
}

std::size_t whole_samples_for(const Partiality& partiality, std::size_t n) {
  if (partiality.part != PartSide::kNone && partiality.area_ratio >= kResampleAbove) return n;
  return whole_samples_at_part_spacing(partiality, n);
}

std::size_t whole_samples_at_part_spacing(const Partiality& partiality, std::size_t n) {
  if (partiality.part == PartSide::kNone || !(partiality.area_ratio > 0)) return n;
  const double m = std::round(static_cast<double>(n) / partiality.area_ratio);
  return static_cast<std::size_t>(std::clamp(m, static_cast<double>(n), static_cast<double>(kMaxWholeSamples * n)));
}

}  // namespace isocorr
