#include "isocorr/mesh/ply_binary.h"

#include <bit>
#include <cstdint>
#include <cstring>
#include <string>

namespace isocorr {
namespace {

// Bytes of a PLY scalar type; 0 for an unknown name.
std::size_t type_size(std::string_view t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "int32" || t == "uint32" || t == "float" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

std::vector<std::string_view> words_of(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    std::size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
    if (j > i) out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

struct Layout {
  std::size_t vertices = 0, faces = 0;
  std::size_t vertex_stride = 0;
  std::size_t x = 0, y = 0, z = 0;        // byte offsets of the float coordinates
  std::size_t face_before = 0;            // scalar bytes before the list
  std::size_t face_after = 0;             // and after it
  std::size_t count_size = 0;             // the list's count type
  bool count_signed = false;
  std::size_t id_size = 0;                // 4: int or uint
  std::size_t body = 0;                   // offset of the first vertex
};

// The layout, or nullopt when it is not the one read here.
std::optional<Layout> layout_of(std::string_view bytes) {
  if constexpr (std::endian::native != std::endian::little) return std::nullopt;
  Layout out;
  enum class In { kNone, kVertex, kFace } in = In::kNone;
  int elements = 0;
  bool list_seen = false, have_x = false, have_y = false, have_z = false, binary = false;
  std::size_t pos = bytes.find('\n');
  if (pos == std::string_view::npos) return std::nullopt;
  ++pos;
  while (pos < bytes.size()) {
    const std::size_t end = bytes.find('\n', pos);
    if (end == std::string_view::npos) return std::nullopt;
    const auto w = words_of(bytes.substr(pos, end - pos));
    pos = end + 1;
    if (w.empty() || w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "end_header") {
      out.body = pos;
      break;
    }
    if (w[0] == "format") {
      if (w.size() < 2 || w[1] != "binary_little_endian") return std::nullopt;
      binary = true;
    } else if (w[0] == "element" && w.size() == 3) {
      const long long count = std::stoll(std::string(w[2]));
      if (count < 0) return std::nullopt;
      ++elements;
      if (elements == 1 && w[1] == "vertex") {
        in = In::kVertex;
        out.vertices = static_cast<std::size_t>(count);
      } else if (elements == 2 && w[1] == "face") {
        in = In::kFace;
        out.faces = static_cast<std::size_t>(count);
      } else {
        return std::nullopt;
      }
    } else if (w[0] == "property" && w.size() >= 3) {
      if (in == In::kVertex) {
        if (w[1] == "list" || w.size() != 3) return std::nullopt;
        const std::size_t size = type_size(w[1]);
        if (size == 0) return std::nullopt;
        const bool is_float = w[1] == "float" || w[1] == "float32";
        std::size_t* at = w[2] == "x" ? &out.x : w[2] == "y" ? &out.y : w[2] == "z" ? &out.z : nullptr;
        bool* have = w[2] == "x" ? &have_x : w[2] == "y" ? &have_y : w[2] == "z" ? &have_z : nullptr;
        if (at) {
          if (!is_float || *have) return std::nullopt;
          *at = out.vertex_stride;
          *have = true;
        }
        out.vertex_stride += size;
      } else if (in == In::kFace) {
        if (w[1] == "list") {
          if (w.size() != 5 || list_seen || (w[4] != "vertex_indices" && w[4] != "vertex_index")) return std::nullopt;
          out.count_size = type_size(w[2]);
          if (out.count_size == 0 || out.count_size > 4 || w[2] == "float" || w[2] == "float32") return std::nullopt;
          out.count_signed = w[2] == "char" || w[2] == "int8" || w[2] == "short" || w[2] == "int16" || w[2] == "int" ||
                             w[2] == "int32";
          if (w[3] != "int" && w[3] != "uint" && w[3] != "int32" && w[3] != "uint32") return std::nullopt;
          out.id_size = 4;
          list_seen = true;
        } else {
          const std::size_t size = type_size(w[1]);
          if (size == 0 || w.size() != 3) return std::nullopt;
          (list_seen ? out.face_after : out.face_before) += size;
        }
      } else {
        return std::nullopt;
      }
    } else {
      return std::nullopt;
    }
  }
  if (!binary || out.body == 0 || elements != 2 || !list_seen || !have_x || !have_y || !have_z) return std::nullopt;
  return out;
}

template <typename T>
T load(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

long long count_at(const char* p, const Layout& l) {
  switch (l.count_size) {
    case 1: return l.count_signed ? load<std::int8_t>(p) : load<std::uint8_t>(p);
    case 2: return l.count_signed ? load<std::int16_t>(p) : load<std::uint16_t>(p);
    default: return l.count_signed ? load<std::int32_t>(p) : load<std::uint32_t>(p);
  }
}

}  // namespace

std::optional<Result<PolygonSoup>> read_binary_ply(std::string_view bytes, std::string_view source_name) {
  std::optional<Layout> found;
  try {
    found = layout_of(bytes);
  } catch (const std::exception&) {
    return std::nullopt;  // a count that is no number: OpenMesh's reader reports it
  }
  if (!found) return std::nullopt;
  const Layout& l = *found;
  const auto truncated = [&](const std::string& what) -> Result<PolygonSoup> {
    return invalid_argument(std::string(source_name) + ": ply body ends early (truncated or corrupt file): " + what);
  };
  const char* p = bytes.data() + l.body;
  const char* const end = bytes.data() + bytes.size();
  const auto left = static_cast<std::size_t>(end - p);
  if (l.vertex_stride == 0 || l.vertices > left / l.vertex_stride) {
    return truncated("the header declares " + std::to_string(l.vertices) + " vertices");
  }
  PolygonSoup soup;
  soup.positions.resize(l.vertices);
  for (std::size_t v = 0; v < l.vertices; ++v, p += l.vertex_stride) {
    soup.positions[v] = {load<float>(p + l.x), load<float>(p + l.y), load<float>(p + l.z)};
  }
  // A face takes at least its count and three ids; more faces than that cannot be in the file.
  const std::size_t min_face = l.face_before + l.count_size + 3 * l.id_size + l.face_after;
  if (l.faces > static_cast<std::size_t>(end - p) / min_face + 1) {
    return truncated("the header declares " + std::to_string(l.faces) + " faces");
  }
  soup.faces.resize(l.faces);
  for (std::size_t f = 0; f < l.faces; ++f) {
    if (static_cast<std::size_t>(end - p) < l.face_before + l.count_size) return truncated("face " + std::to_string(f));
    p += l.face_before;
    const long long count = count_at(p, l);
    p += l.count_size;
    if (count < 0 || static_cast<std::size_t>(end - p) < static_cast<std::size_t>(count) * l.id_size + l.face_after) {
      return truncated("face " + std::to_string(f));
    }
    if (count == 3) {
      for (std::size_t c = 0; c < 3; ++c) soup.faces[f][c] = load<std::uint32_t>(p + c * 4);
    } else {
      soup.faces[f] = {~0u, ~0u, ~0u};
      if (!soup.first_non_triangle) soup.first_non_triangle.emplace(f, static_cast<std::size_t>(count));
    }
    p += static_cast<std::size_t>(count) * l.id_size + l.face_after;
  }
  return soup;
}

}  // namespace isocorr
