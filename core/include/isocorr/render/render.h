// Pictures of a correspondence, as the paper's figures show them: both shapes side by side,
// each matched pair of points marked with the same colour.
#pragma once

#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "isocorr/geodesics/geodesics.h"
#include "isocorr/render/image.h"
#include "isocorr/mesh/mesh.h"

namespace isocorr {

// Colour of match `index` of `count`: hues spread by the golden angle, so neighbours in the
// list differ, saturated enough to read on grey. O(1).
Rgb match_colour(std::size_t index);

// Per-vertex colours of one shape: `base` everywhere, except vertices within `radius` (mesh
// units) of matched vertex i (row i of `rows`), which take match_colour(i); the nearest match
// wins. O(rows V).
std::vector<Rgb> colour_by_matches(const GeodesicRows& rows, double radius, Rgb base = {190, 190, 190});

struct RenderOptions {
  std::size_t width = 1600, height = 800;
  Rgb background = {255, 255, 255};
};

// Renders the source (left half) and the target (right half) with per-vertex colours, Lambert
// shaded with a z-buffer. The view looks along the source's direction of least spread (its
// principal axes: the longest is up); the target is first turned and moved rigidly onto the
// source by the least-squares rotation of the matched vertex pairs (Kabsch), so both appear in
// the same orientation. `matches` are (source vertex, target vertex) pairs, at least 3 for the
// alignment (fewer: the target is only centred). O(F + pixels).
Image render_pair(const TriangleMesh& source, std::span<const Rgb> source_colours, const TriangleMesh& target,
                  std::span<const Rgb> target_colours,
                  std::span<const std::pair<std::uint32_t, std::uint32_t>> matches, const RenderOptions& options = {});

}  // namespace isocorr
