// Checks of a mesh file's layout made before any bytes reach OpenMesh's readers.
//
// OpenMesh trusts what a file declares: a header that claims more elements than the file
// holds, a negative count, a property without a type or a missing keyword makes its readers
// loop at end of file, abort or overrun memory. Every check here reads the bytes once, never
// allocates per declared element, and fails with kInvalidArgument naming the problem; a file
// that passes can be handed to OpenMesh without that risk.
#pragma once

#include <cstddef>
#include <optional>
#include <string_view>

#include "isocorr/util/status.h"

namespace isocorr {

// ASCII OFF: the first word is OFF (optionally prefixed ST, C, N), the vertex, face and edge
// counts are non-negative integers, both vertex and face counts are positive, and the file
// holds at least 3 numbers per declared vertex and 4 per declared face ('#' starts a comment).
// Cost: O(bytes).
Status check_off_layout(std::string_view bytes, std::string_view source_name);

// OBJ: every "v" line has three numbers (then optional ones), every "vt"/"vn" line numbers only,
// every "f" line at least three references "v", "v/t", "v//n" or "v/t/n" whose indices are
// non-zero integers naming an element defined before the line (negative: counted back).
// Other statements (o, g, s, usemtl, ...) are left to the reader. Cost: O(bytes).
Status check_obj_layout(std::string_view bytes, std::string_view source_name);

// PLY (ASCII, binary little- or big-endian): a complete header ("ply", one "format" line,
// "end_header" within the first 64 KiB) with only the elements "vertex" (scalar properties,
// among them x, y and z) and "face" (one list property vertex_indices / vertex_index, of an
// integer count type and integer index type, plus scalars), each with a valid count and known
// types, and a body big enough for what the header declares (binary: exact sizes of the
// scalar parts plus 3 indices per face; ASCII: the number of values). Cost: O(bytes).
Status check_ply_layout(std::string_view bytes, std::string_view source_name);

// 1-based number of the first line of ASCII text holding a "nan" or "inf" token (OpenMesh's
// parsers stop there and misalign the rest); lines starting with '#' or "comment" are skipped.
// Cost: O(bytes).
std::optional<std::size_t> line_with_non_finite_number(std::string_view text);

// True when the bytes have the exact size of a binary STL (84 + 50 x the face count stored at
// offset 80). Cost: O(1).
bool looks_binary_stl(std::string_view bytes);

}  // namespace isocorr
