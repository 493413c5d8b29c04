// Whether one shape of a pair is (likely) only part of the other: a range view, a plane cut,
// a scan with holes, matched against a complete template (the paper's Sec. 7.5.2 setting).
//
// A complete surface has no boundary, or only the small holes of a real mesh (eye sockets, a
// mouth); a part has a boundary as long as its cuts and holes. Boundary length over the square
// root of the area is independent of the scale and of the resolution, so one threshold serves
// every pair: closed meshes of the benchmark sets lie below 0.16, every partial source above
// 3 (the measurements are in docs/algorithm.md).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "isocorr/mesh/edge_graph.h"
#include "isocorr/mesh/mesh.h"
#include "isocorr/geodesics/geodesics.h"
#include "isocorr/matching/distance_scale.h"
#include "isocorr/sampling/sample_set.h"

namespace isocorr {

struct SurfaceOpenness {
  double area = 0;             // of the largest component, mesh units squared
  double boundary_length = 0;  // total length of its boundary edges (one face), mesh units
  double openness = 0;         // boundary_length / sqrt(area); 0 for a closed surface
  std::vector<std::uint32_t> boundary_vertices;  // of the largest component, ascending
};

// Boundary (the graph's boundary edges) and area of the largest component
// (graph.component_labels() == 0). O(F + B log B) for B boundary edges.
SurfaceOpenness surface_openness(const TriangleMesh& mesh, const EdgeGraph& graph);

// A surface at least this open is treated as a part (a cut, a range view, large holes).
inline constexpr double kOpenSurface = 0.5;

enum class PartialMode {
  kAuto,  // partial matching when exactly one shape is open (or both, one much smaller)
  kOn,    // always: the more open shape (ties: the smaller) is the part
  kOff,   // never: the complete-pair pipeline
};
// Parses "auto" / "on" / "off"; false for anything else.
bool parse_partial_mode(const std::string& name, PartialMode& out);
const char* partial_mode_name(PartialMode mode);

enum class PartSide { kNone, kSource, kTarget };
const char* part_side_name(PartSide side);  // "none" / "source" / "target"

struct Partiality {
  PartSide part = PartSide::kNone;
  double source_openness = 0, target_openness = 0;
  double area_ratio = 1;  // part area / whole area in mesh units (source / target when none)
  std::string reason;     // one sentence: why the pair is, or is not, partial
};

// Decides from the two surfaces' openness and areas. Under kAuto both shapes open means two
// scans: partial only when one has under 0.8 of the other's area. O(1).
Partiality detect_partiality(const SurfaceOpenness& source, const SurfaceOpenness& target, PartialMode mode);

// The whole's own samples that no match lies near, given the rows of the final matches on the
// whole (match order): a sample is uncovered when its distance to the nearest match exceeds
// 1.5 x the median distance between neighbouring matches. O(N^2).
std::vector<std::uint32_t> uncovered_samples(const SampleSet& whole, const GeodesicRows& rows);

// Whether a part's map has a hole inside the image of the part's interior. Around a match whose
// sample lies deep in the part (`interior`, one flag per match), a right map places the images of
// the part's surface on every side; a misplaced region leaves a hole where it belongs and an
// island where it went, and the interior matches beside either see whole vertices that no match
// lies near. Counts the interior matches with a whole vertex within 2 x the median distance
// between neighbouring matches that lies over 1.5 x that distance from every match
// (uncovered_samples' test, at every vertex). `rows`: the final matches' rows on the whole, match
// order, raw units. O(N V) for V vertices of the whole.
struct InteriorGaps {
  std::uint32_t interior = 0;  // interior matches
  std::uint32_t beside_gaps = 0;  // of those, the ones with a hole beside them
};
InteriorGaps interior_gaps(const GeodesicRows& rows, std::span<const std::uint8_t> interior);

// A small part onto its whole is matched with the whole sampled at the part's spacing: N /
// (part area / whole area) samples (the paper's dummy genes, Sec. 7.5.2), so that about N of
// them lie where the part's N samples go; at most kMaxWholeSamples x N, the count at the
// smallest area share whose units are trusted (kPartAreaMin): fewer would leave a small part
// too few places on the whole and stretch its map over more than its region. A part covering at
// least kResampleAbove of the whole keeps N on both: a range view spans the whole body, and N
// samples on the whole make its map cover both sides rather than fold onto one
// (docs/algorithm.md has the measurements). N itself when there is no part. O(1).
inline constexpr double kResampleAbove = 0.4;
inline constexpr std::size_t kMaxWholeSamples = static_cast<std::size_t>(1.0 / kPartAreaMin + 0.5);
std::size_t whole_samples_for(const Partiality& partiality, std::size_t n);
// The same without the kResampleAbove exception: N / area ratio, in [N, kMaxWholeSamples N]. O(1).
std::size_t whole_samples_at_part_spacing(const Partiality& partiality, std::size_t n);

}  // namespace isocorr
