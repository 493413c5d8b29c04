#include "isocorr/mesh/mesh_layout.h"

#include <algorithm>
#include <charconv>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <system_error>
#include <vector>

namespace isocorr {

// OpenMesh's ASCII parsers stop at a "nan" or "inf" token and leave the rest of the file
// misaligned, so such coordinates are found here first and named (line number).
std::optional<std::size_t> line_with_non_finite_number(std::string_view text) {
  std::size_t line = 1, start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view l = text.substr(start, end - start);
    const auto text_start = l.find_first_not_of(" \t\r");
    const bool comment = text_start != std::string_view::npos &&
                         (l[text_start] == '#' || l.substr(text_start).rfind("comment", 0) == 0);
    if (!comment) {
      std::size_t i = 0;
      while (i < l.size()) {
        while (i < l.size() && (l[i] == ' ' || l[i] == '\t' || l[i] == '\r')) ++i;
        std::size_t j = i;
        while (j < l.size() && l[j] != ' ' && l[j] != '\t' && l[j] != '\r') ++j;
        // Under 32 characters, digits, signs, points and an exponent cannot spell a non-finite
        // value except by overflow (1e999), so tokens without a letter other than e/E are
        // skipped and plain numbers go through from_chars; only the rest meets strtod.
        if (j > i && j - i < 32) {
          const char* first = l.data() + i;
          const char* last = l.data() + j;
          bool letters = false, exponent = false;
          for (const char* c = first; c != last; ++c) {
            if (*c == 'e' || *c == 'E') {
              exponent = true;
            } else if (static_cast<unsigned char>((*c | 0x20) - 'a') < 26) {  // an ASCII letter
              letters = true;
            }
          }
          if (letters || exponent) {
            double v = 0;
            const auto r = std::from_chars(first, last, v);
            if (r.ec == std::errc() && r.ptr == last) {
              if (!std::isfinite(v)) return line;
            } else if (letters || r.ec == std::errc::result_out_of_range || *first == '+') {
              char token[32];
              std::memcpy(token, first, static_cast<std::size_t>(last - first));
              token[last - first] = '\0';
              char* stop = nullptr;
              const double w = std::strtod(token, &stop);
              if (stop == token + (last - first) && !std::isfinite(w)) return line;
            }
          }
        }
        i = j;
      }
    }
    start = end + 1;
    ++line;
  }
  return std::nullopt;
}

namespace {

// Whitespace-separated words of one line, into `words` (cleared first; its capacity is reused).
void split_words(std::string_view line, std::vector<std::string_view>& words) {
  words.clear();
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    std::size_t j = i;
    while (j < line.size() && !std::isspace(static_cast<unsigned char>(line[j]))) ++j;
    if (j > i) words.push_back(line.substr(i, j - i));
    i = j;
  }
}

std::vector<std::string_view> split_words(std::string_view line) {
  std::vector<std::string_view> words;
  split_words(line, words);
  return words;
}

// Lines of an ASCII text with '#' comments removed and blank lines skipped, split into words.
class LineCursor {
 public:
  explicit LineCursor(std::string_view text) : text_(text) {}
  // Words of the next non-blank line; false at the end of the text.
  bool next(std::vector<std::string_view>* words) {
    while (pos_ < text_.size()) {
      std::size_t end = text_.find('\n', pos_);
      if (end == std::string_view::npos) end = text_.size();
      std::string_view line = text_.substr(pos_, end - pos_);
      pos_ = end + 1;
      ++line_number_;
      if (const auto hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
      split_words(line, *words);
      if (!words->empty()) return true;
    }
    return false;
  }
  std::size_t line_number() const { return line_number_; }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t line_number_ = 0;
};

bool parse_non_negative(std::string_view word, long long* out) {
  if (word.empty() || word.size() > 12) return false;
  long long v = 0;
  for (char c : word) {
    if (c < '0' || c > '9') return false;
    v = v * 10 + (c - '0');
  }
  *out = v;
  return true;
}

// True when the whole word is a decimal number: an integer (optionally signed) when
// `integer`, otherwise any finite or non-finite floating-point literal strtod accepts.
bool is_number(std::string_view word, bool integer) {
  if (word.empty() || word.size() > 64) return false;
  const char* first = word.data();
  const char* last = word.data() + word.size();
  if (*first == '+') ++first;
  if (integer) {
    long long v = 0;
    const auto r = std::from_chars(first, last, v);
    return r.ec == std::errc() && r.ptr == last;
  }
  double v = 0;
  const auto r = std::from_chars(first, last, v);
  return r.ec == std::errc() && r.ptr == last;
}

}  // namespace

// OFF is read record by record, one vertex or face per line (as every OFF writer does): the
// walk checks each record's shape so that OpenMesh's reader, which trusts the counts, never
// runs past the end.
Status check_off_layout(std::string_view text, std::string_view name) {
  const std::string where(name);
  auto bad = [&](const std::string& what) { return invalid_argument(where + ": " + what); };
  LineCursor lines(text);
  std::vector<std::string_view> words;
  if (!lines.next(&words)) return bad("empty OFF file");
  const std::string magic(words[0]);
  const bool off_keyword = magic.size() >= 3 && magic.compare(magic.size() - 3, 3, "OFF") == 0;
  if (!off_keyword) return bad("not an OFF file (the first word is not OFF, COFF, NOFF or STOFF)");
  if (magic.substr(0, magic.size() - 3).find_first_not_of("STCN") != std::string::npos) {
    return bad("OFF variant '" + magic.substr(0, 32) + "' is not supported (only 3D OFF, COFF, NOFF and STOFF)");
  }
  // The counts follow the keyword on its line or on the next one.
  std::vector<std::string_view> counts_words(words.begin() + 1, words.end());
  if (counts_words.empty()) {
    if (!lines.next(&words)) return bad("OFF header lacks the vertex, face and edge counts");
    counts_words = words;
  }
  // OpenMesh reads three counts whatever the line holds: with fewer it would take the rest from
  // the first vertex and misread every line after it (a fuzzed file asked for 2 GiB).
  if (counts_words.size() < 3) {
    return bad("OFF header has only " + std::to_string(counts_words.size()) +
               " counts; it needs the vertex, face and edge counts (the edge count may be 0)");
  }
  long long counts[3] = {0, 0, 0};
  const char* names[3] = {"vertex", "face", "edge"};
  for (std::size_t c = 0; c < 3; ++c) {
    if (!parse_non_negative(counts_words[c], &counts[c]) || counts[c] > 0x7fffffffLL) {
      return bad(std::string("OFF header has an invalid ") + names[c] + " count '" +
                 std::string(counts_words[c].substr(0, 32)) + "'");
    }
  }
  const long long n_vertices = counts[0], n_faces = counts[1];
  if (n_vertices == 0) return bad("no vertices");
  if (n_faces == 0) return bad("no faces (a point cloud cannot be matched)");
  const auto truncated = [&](const char* what, long long index, long long count) {
    return bad("truncated or corrupt: the file ends at " + std::string(what) + " " +
               std::to_string(index) + " of the " + std::to_string(count) + " its header declares");
  };
  for (long long v = 0; v < n_vertices; ++v) {
    if (!lines.next(&words)) return truncated("vertex", v, n_vertices);
    if (words.size() < 3) {
      return bad("line " + std::to_string(lines.line_number()) + ": vertex " + std::to_string(v) +
                 " has fewer than 3 coordinates");
    }
    for (std::size_t c = 0; c < 3; ++c) {
      if (!is_number(words[c], false)) {
        return bad("line " + std::to_string(lines.line_number()) + ": vertex " + std::to_string(v) +
                   " has a coordinate '" + std::string(words[c].substr(0, 32)) + "' that is not a number");
      }
    }
  }
  constexpr long long kMaxPolygon = 1024;
  for (long long f = 0; f < n_faces; ++f) {
    if (!lines.next(&words)) return truncated("face", f, n_faces);
    long long corners = 0;
    if (!parse_non_negative(words[0], &corners) || corners > kMaxPolygon) {
      return bad("line " + std::to_string(lines.line_number()) + ": face " + std::to_string(f) +
                 " has an invalid corner count '" + std::string(words[0].substr(0, 32)) + "'");
    }
    // OpenMesh's reader runs away on faces with fewer than three corners.
    if (corners < 3) {
      return bad("line " + std::to_string(lines.line_number()) + ": face " + std::to_string(f) + " has " +
                 std::to_string(corners) + " corners (at least 3)");
    }
    if (static_cast<long long>(words.size()) < corners + 1) {
      return bad("line " + std::to_string(lines.line_number()) + ": face " + std::to_string(f) +
                 " lists fewer than its " + std::to_string(corners) + " vertex ids");
    }
    for (long long k = 1; k <= corners; ++k) {
      long long id = 0;
      if (!parse_non_negative(words[static_cast<std::size_t>(k)], &id)) {
        return bad("line " + std::to_string(lines.line_number()) + ": face " + std::to_string(f) +
                   " has an invalid vertex id '" +
                   std::string(words[static_cast<std::size_t>(k)].substr(0, 32)) + "'");
      }
    }
  }
  return Ok{};
}

bool looks_binary_stl(std::string_view bytes) {
  if (bytes.size() < 84) return false;
  std::uint32_t faces = 0;
  std::memcpy(&faces, bytes.data() + 80, sizeof faces);
  return bytes.size() == 84 + 50ull * faces;
}


Status check_obj_layout(std::string_view text, std::string_view name) {
  const std::string where(name);
  long long counts[3] = {0, 0, 0};  // v, vt, vn defined so far
  std::size_t start = 0, line_number = 0;
  const auto index_ok = [](std::string_view part, long long defined) {
    long long v = 0;
    std::string_view digits = part;
    const bool negative = !digits.empty() && digits.front() == '-';
    if (negative) digits.remove_prefix(1);
    if (!parse_non_negative(digits, &v) || v == 0) return false;
    return v <= defined;
  };
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(start, end - start);
    start = end + 1;
    ++line_number;
    if (const auto hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
    const auto words = split_words(line);
    if (words.empty()) continue;
    const std::string at = where + ": line " + std::to_string(line_number);
    const std::string_view key = words[0];
    if (key == "v" || key == "vt" || key == "vn") {
      const std::size_t needed = key == "v" ? 3 : 1;
      if (words.size() < needed + 1) return invalid_argument(at + ": '" + std::string(key) + "' needs " + std::to_string(needed) + " numbers");
      for (std::size_t k = 1; k < words.size(); ++k) {
        if (!is_number(words[k], false)) {
          return invalid_argument(at + ": '" + std::string(words[k].substr(0, 32)) + "' is not a number");
        }
      }
      ++counts[key == "v" ? 0 : key == "vt" ? 1 : 2];
    } else if (key == "f") {
      if (words.size() < 4) return invalid_argument(at + ": a face needs at least three vertices");
      for (std::size_t k = 1; k < words.size(); ++k) {
        std::string_view ref = words[k];
        std::string_view parts[3];
        std::size_t n_parts = 0;
        while (n_parts < 3) {
          const auto slash = ref.find('/');
          parts[n_parts++] = ref.substr(0, slash);
          if (slash == std::string_view::npos) {
            ref = {};
            break;
          }
          ref.remove_prefix(slash + 1);
        }
        if (!ref.empty()) return invalid_argument(at + ": malformed vertex reference '" + std::string(words[k].substr(0, 32)) + "'");
        for (std::size_t p = 0; p < n_parts; ++p) {
          if (p > 0 && parts[p].empty()) continue;  // "v//n": no texture index
          if (!index_ok(parts[p], counts[p])) {
            return invalid_argument(at + ": vertex reference '" + std::string(words[k].substr(0, 32)) +
                                    "' does not name an element defined before it");
          }
        }
      }
    }
  }
  return Ok{};
}

namespace {

struct PlyProperty {
  bool list = false;
  int count_size = 0;   // bytes of a list's count (binary)
  int value_size = 0;   // bytes of a scalar, or of each list item (binary)
  bool count_integer = false;
  bool value_integer = false;
  std::string name;
};

struct PlyElement {
  std::string name;
  long long count = 0;
  std::vector<PlyProperty> properties;
};

// Size in bytes of a PLY scalar type and whether it is an integer type; 0 for unknown words.
int ply_type_size(std::string_view type, bool* integer) {
  struct Entry { std::string_view name; int size; bool integer; };
  static constexpr Entry kTypes[] = {
      {"char", 1, true},   {"int8", 1, true},    {"uchar", 1, true},  {"uint8", 1, true},
      {"short", 2, true},  {"int16", 2, true},   {"ushort", 2, true}, {"uint16", 2, true},
      {"int", 4, true},    {"int32", 4, true},   {"uint", 4, true},   {"uint32", 4, true},
      {"float", 4, false}, {"float32", 4, false}, {"double", 8, false}, {"float64", 8, false}};
  for (const Entry& e : kTypes) {
    if (e.name == type) {
      *integer = e.integer;
      return e.size;
    }
  }
  return 0;
}


// Reads an unsigned or signed integer of `size` bytes at `p` in the file's byte order.
long long read_binary_integer(const unsigned char* p, int size, bool big_endian, bool is_signed) {
  unsigned long long v = 0;
  for (int k = 0; k < size; ++k) {
    const int shift = big_endian ? (size - 1 - k) * 8 : k * 8;
    v |= static_cast<unsigned long long>(p[k]) << shift;
  }
  if (is_signed && size < 8 && (v >> (size * 8 - 1)) != 0) {
    return static_cast<long long>(v) - (1LL << (size * 8));
  }
  return static_cast<long long>(v);
}

// Cursor over the whitespace-separated values of an ASCII PLY body.
class WordCursor {
 public:
  explicit WordCursor(std::string_view text) : text_(text) {}
  std::optional<std::string_view> next() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
    if (pos_ >= text_.size()) return std::nullopt;
    std::size_t end = pos_;
    while (end < text_.size() && !std::isspace(static_cast<unsigned char>(text_[end]))) ++end;
    std::string_view word = text_.substr(pos_, end - pos_);
    pos_ = end;
    return word;
  }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
};

}  // namespace

Status check_ply_layout(std::string_view bytes, std::string_view name) {
  const std::string where(name);
  auto bad = [&](const std::string& what) { return invalid_argument(where + ": " + what); };
  constexpr std::size_t kMaxHeader = 64 * 1024;
  if (bytes.substr(0, 3) != "ply" || bytes.size() < 4 || (bytes[3] != '\n' && bytes[3] != '\r')) {
    return bad("not a PLY file (it does not start with 'ply')");
  }
  // Header lines up to and including "end_header".
  std::vector<PlyElement> elements;
  std::string format;
  std::size_t body_start = std::string_view::npos;
  std::size_t pos = bytes.find('\n') + 1;
  std::size_t line_number = 1;
  while (pos < bytes.size() && pos < kMaxHeader) {
    std::size_t end = bytes.find('\n', pos);
    if (end == std::string_view::npos) break;
    ++line_number;
    std::string_view line = bytes.substr(pos, end - pos);
    pos = end + 1;
    const auto words = split_words(line);
    const std::string at = "PLY header line " + std::to_string(line_number);
    if (words.empty()) continue;
    const std::string_view key = words[0];
    if (key == "comment" || key == "obj_info") continue;
    if (key == "end_header") {
      body_start = pos;
      break;
    }
    if (key == "format") {
      if (words.size() != 3 || (words[1] != "ascii" && words[1] != "binary_little_endian" &&
                                words[1] != "binary_big_endian")) {
        return bad(at + ": unknown format (expected ascii, binary_little_endian or binary_big_endian)");
      }
      // 1.0 is the only PLY version; OpenMesh's reader loops on anything else.
      if (words[2] != "1.0" && words[2] != "1") return bad(at + ": PLY version must be 1.0");
      if (!format.empty()) return bad(at + ": a second format line");
      format = std::string(words[1]);
      continue;
    }
    if (key == "element") {
      long long count = 0;
      if (words.size() != 3 || !parse_non_negative(words[2], &count) || count > 0x7fffffffLL) {
        return bad(at + ": an element needs a name and a non-negative count");
      }
      if (words[1] != "vertex" && words[1] != "face") {
        return bad(at + ": element '" + std::string(words[1]) +
                   "' is not supported (only vertex and face)");
      }
      for (const auto& e : elements) {
        if (e.name == words[1]) return bad(at + ": element '" + e.name + "' is declared twice");
      }
      if (words[1] == "face" && elements.empty()) return bad(at + ": faces are declared before vertices");
      elements.push_back({std::string(words[1]), count, {}});
      continue;
    }
    if (key == "property") {
      if (elements.empty()) return bad(at + ": a property before any element");
      PlyProperty p;
      if (words.size() == 5 && words[1] == "list") {
        p.list = true;
        p.count_size = ply_type_size(words[2], &p.count_integer);
        p.value_size = ply_type_size(words[3], &p.value_integer);
        p.name = std::string(words[4]);
        if (p.count_size == 0 || p.value_size == 0 || !p.count_integer) {
          return bad(at + ": a list property needs an integer count type and a known value type");
        }
      } else if (words.size() == 3) {
        p.value_size = ply_type_size(words[1], &p.value_integer);
        p.name = std::string(words[2]);
        if (p.value_size == 0) return bad(at + ": unknown property type '" + std::string(words[1]) + "'");
      } else {
        return bad(at + ": a property needs a type and a name");
      }
      elements.back().properties.push_back(std::move(p));
      continue;
    }
    return bad(at + ": unexpected keyword '" + std::string(key.substr(0, 32)) + "'");
  }
  if (body_start == std::string_view::npos) return bad("PLY header has no end_header (truncated or not a PLY file)");
  if (format.empty()) return bad("PLY header has no format line");
  const PlyElement* vertex = nullptr;
  const PlyElement* face = nullptr;
  for (const auto& e : elements) (e.name == "vertex" ? vertex : face) = &e;
  if (vertex == nullptr || vertex->count == 0) return bad("no vertices");
  if (face == nullptr || face->count == 0) return bad("no faces (a point cloud cannot be matched)");
  for (const char* axis : {"x", "y", "z"}) {
    const bool found = std::any_of(vertex->properties.begin(), vertex->properties.end(),
                                   [&](const PlyProperty& p) { return !p.list && p.name == axis; });
    if (!found) return bad(std::string("PLY vertices have no '") + axis + "' property");
  }
  for (const auto& p : vertex->properties) {
    if (p.list) return bad("PLY vertex list property '" + p.name + "' is not supported");
  }
  int lists = 0;
  for (const auto& p : face->properties) {
    if (!p.list) continue;
    if ((p.name != "vertex_indices" && p.name != "vertex_index") || !p.value_integer) {
      return bad("PLY face list property '" + p.name +
                 "' is not supported (only an integer vertex_indices list)");
    }
    ++lists;
  }
  if (lists != 1) return bad("PLY faces need exactly one vertex_indices list");

  // The body: walk every declared element record, never past the end of the bytes.
  const std::string_view body = bytes.substr(body_start);
  const auto truncated = [&](const PlyElement& e, long long index) {
    return bad("truncated or corrupt: the body ends inside " + e.name + " " +
               std::to_string(index) + " of " + std::to_string(e.count));
  };
  constexpr long long kMaxListLength = 1024;
  const auto not_a_number = [&](const PlyElement& e, long long index, std::string_view word) {
    return bad(e.name + " " + std::to_string(index) + " holds '" + std::string(word.substr(0, 32)) +
               "', which is not a number of its declared type");
  };
  if (format == "ascii") {
    WordCursor words(body);
    for (const auto& e : elements) {
      for (long long i = 0; i < e.count; ++i) {
        for (const auto& p : e.properties) {
          const auto w = words.next();
          if (!w) return truncated(e, i);
          if (!p.list) {
            if (!is_number(*w, p.value_integer)) return not_a_number(e, i, *w);
            continue;
          }
          long long n = 0;
          if (!parse_non_negative(*w, &n) || n > kMaxListLength) {
            return bad(e.name + " " + std::to_string(i) + " has an invalid list length '" +
                       std::string(w->substr(0, 32)) + "'");
          }
          for (long long k = 0; k < n; ++k) {
            const auto item = words.next();
            if (!item) return truncated(e, i);
            if (!is_number(*item, p.value_integer)) return not_a_number(e, i, *item);
          }
        }
      }
    }
    return Ok{};
  }
  const bool big_endian = format == "binary_big_endian";
  const auto* data = reinterpret_cast<const unsigned char*>(body.data());
  const std::size_t size = body.size();
  std::size_t offset = 0;
  for (const auto& e : elements) {
    std::size_t fixed = 0;
    bool has_list = false;
    for (const auto& p : e.properties) {
      if (p.list) {
        has_list = true;
      } else {
        fixed += static_cast<std::size_t>(p.value_size);
      }
    }
    if (!has_list) {
      const auto need = static_cast<unsigned long long>(e.count) * fixed;
      if (need > size - offset) {
        return truncated(e, fixed == 0 ? 0 : static_cast<long long>((size - offset) / fixed));
      }
      offset += static_cast<std::size_t>(need);
      continue;
    }
    for (long long i = 0; i < e.count; ++i) {
      for (const auto& p : e.properties) {
        if (!p.list) {
          if (static_cast<std::size_t>(p.value_size) > size - offset) return truncated(e, i);
          offset += static_cast<std::size_t>(p.value_size);
          continue;
        }
        if (static_cast<std::size_t>(p.count_size) > size - offset) return truncated(e, i);
        const long long n = read_binary_integer(data + offset, p.count_size, big_endian, false);
        offset += static_cast<std::size_t>(p.count_size);
        if (n > kMaxListLength) {
          return bad(e.name + " " + std::to_string(i) + " has an invalid list length " + std::to_string(n));
        }
        const auto items = static_cast<std::size_t>(n) * static_cast<std::size_t>(p.value_size);
        if (items > size - offset) return truncated(e, i);
        offset += items;
      }
    }
  }
  return Ok{};
}

}  // namespace isocorr
