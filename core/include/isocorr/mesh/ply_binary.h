// Binary PLY as scanners write it, read straight from the bytes: a vertex element of scalar
// properties with float x, y, z, then a face element whose one list holds the vertex ids (any
// other scalar properties skipped). OpenMesh's PLY reader goes through a property callback per
// value; this is a copy per value, at the speed of the memory the file is in.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string_view>
#include <utility>
#include <vector>

#include "isocorr/mesh/mesh.h"
#include "isocorr/util/status.h"
#include "isocorr/util/vec3.h"

namespace isocorr {

// What a polygon file held, before the triangle checks (mesh_io.cpp makes the mesh of it).
struct PolygonSoup {
  std::vector<Vec3> positions;              // file order
  // File order, each id's 32 bits as the file holds them (a negative id is 2^32 plus it, so at
  // least 2^31); {~0u, ~0u, ~0u} for a face that is no triangle. The mesh's own triangles type,
  // so that a valid soup's faces become the mesh's without a copy.
  std::vector<Triangle> faces;
  std::optional<std::pair<std::size_t, std::size_t>> first_non_triangle;  // (face, its size)
};

// Parses `bytes` (a whole PLY file whose header check_ply_layout accepted) when its layout is the
// one above: binary_little_endian on a little-endian machine, exactly the elements vertex then
// face, the vertex properties scalars (x, y and z float), the face's vertex_indices (or
// vertex_index) a list of char/uchar/short/ushort/int/uint counts and int/uint ids.
// Returns nullopt for any other layout (the caller reads it with OpenMesh), else the soup or
// kInvalidArgument naming `source_name` when the body is shorter than its header says. Ids are
// not range-checked here. O(file size); allocates only what the remaining bytes can hold.
std::optional<Result<PolygonSoup>> read_binary_ply(std::string_view bytes, std::string_view source_name);

}  // namespace isocorr
