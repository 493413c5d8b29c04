// Mesh ids of the protocol: a mesh is named by the SHA-256 of its bytes, so the same file is
// stored once and an upload can be checked end to end. Shared by the daemon and its clients.
#pragma once

#include <string>
#include <string_view>

namespace isocorr {

// SHA-256 fed in pieces (an upload's chunks as they arrive). Not copyable. O(bytes) in all.
class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;
  void update(std::string_view bytes);
  // 64 lower-case hexadecimal digits of everything fed so far; the hasher is spent after it.
  std::string hex();

 private:
  void* context_;  // EVP_MD_CTX
};

// 64 lower-case hexadecimal digits of the bytes' SHA-256 (OpenSSL). O(bytes).
std::string sha256_hex(std::string_view bytes);
// "sha256:" + sha256_hex(bytes): the id the daemon stores the mesh under. O(bytes).
std::string mesh_id_of(std::string_view bytes);

}  // namespace isocorr
