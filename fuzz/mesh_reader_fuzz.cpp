// libFuzzer target: every mesh reader on arbitrary bytes. The first byte picks the format;
// the rest is the file. Any crash, hang or sanitizer report is a bug; errors are fine.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "isocorr/mesh/mesh_io.h"
#include "isocorr/mesh/mesh_layout.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  static constexpr isocorr::MeshFormat kFormats[] = {isocorr::MeshFormat::kOff, isocorr::MeshFormat::kObj,
                                                     isocorr::MeshFormat::kPly, isocorr::MeshFormat::kStl};
  const auto format = kFormats[data[0] % 4];
  const std::string_view bytes(reinterpret_cast<const char*>(data + 1), size - 1);
  auto mesh = isocorr::read_mesh_from_memory(bytes, format, "fuzz");
  if (mesh) (void)isocorr::check_mesh(*mesh);
  return 0;
}
