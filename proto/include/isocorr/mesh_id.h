// Mesh ids of the protocol: a mesh is named by the SHA-256 of its bytes, so the same file is
// stored once and an upload can be checked end to end. Shared by the daemon and its clients.
#pragma once

#include <string>
#include <string_view>

namespace isocorr {

// 64 lower-case hexadecimal digits of the bytes' SHA-256 (OpenSSL). O(bytes).
std::string sha256_hex(std::string_view bytes);
// "sha256:" + sha256_hex(bytes): the id the daemon stores the mesh under. O(bytes).
std::string mesh_id_of(std::string_view bytes);

}  // namespace isocorr
