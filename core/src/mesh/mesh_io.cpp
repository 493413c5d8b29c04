#include "isocorr/mesh/mesh_io.h"

#include "isocorr/mesh/mesh_layout.h"
#include "isocorr/mesh/ply_binary.h"

#include <OpenMesh/Core/IO/IOManager.hh>
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/IO/importer/BaseImporter.hh>
#include <OpenMesh/Core/IO/reader/OFFReader.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <fstream>
#include <cstring>
#include <mutex>
#include <optional>
#include <sstream>
#include <streambuf>
#include <system_error>

namespace isocorr {
namespace {

using OpenMesh::Vec2f;
using OpenMesh::Vec3d;
using OpenMesh::Vec3f;
using OpenMesh::Vec3uc;
using OpenMesh::Vec4f;
using OpenMesh::Vec4uc;
using OpenMesh::VertexHandle;

// OpenMesh readers push what they parse into a BaseImporter. This one keeps the raw soup:
// positions in file order and every face as the file listed it, including the faces that a
// half-edge mesh would reject (non-manifold ones), so that the edge graph sees all of them.
// Thrown from inside an OpenMesh reader to stop it: the file claims more elements than its
// size can hold (a hostile or corrupt header), which would otherwise make the reader loop and
// allocate for every declared element.
struct TooManyElements {
  std::string what;
};

class SoupImporter final : public OpenMesh::IO::BaseImporter {
 public:
  // Every vertex or face needs at least a few bytes in any format; anything beyond
  // bytes / 4 elements cannot be real.
  explicit SoupImporter(std::size_t bytes) : max_elements_(bytes / 4 + 16) {}
  std::vector<Vec3> positions;
  // Faces flat, three ids each (one allocation for the file, not one per face): only the first
  // face that is not a triangle is remembered, since it makes the file an error anyway.
  std::vector<std::array<int, 3>> faces;
  std::optional<std::pair<std::size_t, std::size_t>> first_non_triangle;  // (face, its size)

  VertexHandle add_vertex(const Vec3f& p) override { return push({p[0], p[1], p[2]}); }
  VertexHandle add_vertex(const Vec3d& p) override { return push({p[0], p[1], p[2]}); }
  VertexHandle add_vertex() override { return push({0, 0, 0}); }
  OpenMesh::HalfedgeHandle add_edge(VertexHandle, VertexHandle) override { return OpenMesh::HalfedgeHandle(); }
  OpenMesh::FaceHandle add_face(const VHandles& indices) override {
    if (faces.size() >= max_elements_) throw TooManyElements{"more faces than the file can hold"};
    std::array<int, 3> face{-1, -1, -1};
    if (indices.size() == 3) {
      for (std::size_t c = 0; c < 3; ++c) face[c] = indices[c].idx();
    } else if (!first_non_triangle) {
      first_non_triangle.emplace(faces.size(), indices.size());
    }
    faces.push_back(face);
    return OpenMesh::FaceHandle(static_cast<int>(faces.size() - 1));
  }
  OpenMesh::FaceHandle add_face(OpenMesh::HalfedgeHandle) override { return OpenMesh::FaceHandle(); }
  void set_point(VertexHandle vh, const Vec3f& p) override {
    if (vh.idx() >= 0 && static_cast<std::size_t>(vh.idx()) < positions.size())
      positions[static_cast<std::size_t>(vh.idx())] = {p[0], p[1], p[2]};
  }
  void add_face_texcoords(OpenMesh::FaceHandle, VertexHandle, const std::vector<Vec2f>&) override {}
  void add_face_texcoords(OpenMesh::FaceHandle, VertexHandle, const std::vector<Vec3f>&) override {}
  void set_face_texindex(OpenMesh::FaceHandle, int) override {}
  void set_halfedge(VertexHandle, OpenMesh::HalfedgeHandle) override {}
  void set_normal(VertexHandle, const Vec3f&) override {}
  void set_normal(VertexHandle, const Vec3d&) override {}
  void set_color(VertexHandle, const Vec3uc&) override {}
  void set_color(VertexHandle, const Vec4uc&) override {}
  void set_color(VertexHandle, const Vec3f&) override {}
  void set_color(VertexHandle, const Vec4f&) override {}
  void set_texcoord(VertexHandle, const Vec2f&) override {}
  void set_status(VertexHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_next(OpenMesh::HalfedgeHandle, OpenMesh::HalfedgeHandle) override {}
  void set_face(OpenMesh::HalfedgeHandle, OpenMesh::FaceHandle) override {}
  void request_face_texcoords2D() override {}
  void set_texcoord(OpenMesh::HalfedgeHandle, const Vec2f&) override {}
  void set_texcoord(VertexHandle, const Vec3f&) override {}
  void set_texcoord(OpenMesh::HalfedgeHandle, const Vec3f&) override {}
  void set_status(OpenMesh::HalfedgeHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_color(OpenMesh::EdgeHandle, const Vec3uc&) override {}
  void set_color(OpenMesh::EdgeHandle, const Vec4uc&) override {}
  void set_color(OpenMesh::EdgeHandle, const Vec3f&) override {}
  void set_color(OpenMesh::EdgeHandle, const Vec4f&) override {}
  void set_status(OpenMesh::EdgeHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_normal(OpenMesh::FaceHandle, const Vec3f&) override {}
  void set_normal(OpenMesh::FaceHandle, const Vec3d&) override {}
  void set_color(OpenMesh::FaceHandle, const Vec3uc&) override {}
  void set_color(OpenMesh::FaceHandle, const Vec4uc&) override {}
  void set_color(OpenMesh::FaceHandle, const Vec3f&) override {}
  void set_color(OpenMesh::FaceHandle, const Vec4f&) override {}
  void set_status(OpenMesh::FaceHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void add_texture_information(int, std::string) override {}
  bool is_triangle_mesh() const override { return false; }
  // Declared counts come from the file header; reserving them would let a hostile header
  // ("1000000000 vertices") allocate gigabytes before a single line is read.
  void reserve(unsigned int, unsigned int, unsigned int) override {}
  std::size_t n_vertices() const override { return positions.size(); }
  std::size_t n_faces() const override { return faces.size(); }
  std::size_t n_edges() const override { return 0; }

 private:
  VertexHandle push(const Vec3& p) {
    if (positions.size() >= max_elements_) throw TooManyElements{"more vertices than the file can hold"};
    positions.push_back(p);
    return VertexHandle(static_cast<int>(positions.size() - 1));
  }
  std::size_t max_elements_;
};

// OpenMesh reports parse problems on its own global streams (omerr/omlog). They are silenced
// once; our own messages say what went wrong.
void silence_openmesh() {
  static std::once_flag once;
  std::call_once(once, [] {
    omerr().disable();
    omlog().disable();
    omout().disable();
  });
}

// OpenMesh's readers and writers are process-wide singletons that keep per-file state in
// members (the PLY reader's property maps, for one), so two files parsed at once corrupt each
// other. Every call into them holds this lock.
std::mutex& openmesh_io_mutex() {
  static std::mutex m;
  return m;
}

// OFF files, the common case, need not wait for each other: the OFF reader keeps its per-file
// state in its own members, so each parse takes a reader instance of its own from this pool.
// Instances are made on demand (as many as parses ever ran at once) and never destroyed:
// OpenMesh's manager keeps a pointer to every reader it registered. A new instance registers
// itself with that manager, so it is made under the lock above; the pooled instances are never
// reached through the manager (OFF is read only here), whose other reads only ask each module
// for its extensions.
class OffReaderPool {
 public:
  OpenMesh::IO::_OFFReader_* acquire() {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      if (!free_.empty()) {
        auto* r = free_.back();
        free_.pop_back();
        return r;
      }
    }
    const std::lock_guard<std::mutex> lock(openmesh_io_mutex());
    return new OpenMesh::IO::_OFFReader_();  // registered for good: see above
  }
  void release(OpenMesh::IO::_OFFReader_* r) {
    const std::lock_guard<std::mutex> lock(mutex_);
    free_.push_back(r);
  }

 private:
  std::mutex mutex_;
  std::vector<OpenMesh::IO::_OFFReader_*> free_;
};

// A read-only stream buffer over bytes held elsewhere (no copy). Forward reading only.
class ViewStreamBuffer : public std::streambuf {
 public:
  explicit ViewStreamBuffer(std::string_view bytes) {
    char* p = const_cast<char*>(bytes.data());  // never written through: get area only
    setg(p, p, p + bytes.size());
  }
};

OffReaderPool& off_readers() {
  static OffReaderPool* pool = new OffReaderPool();  // never destroyed, like its readers
  return *pool;
}

std::string lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

// The face-side checks of soup_to_mesh, and their message for face f's corner id.
Error bad_face_id(std::string_view name, std::size_t f, long long id, std::size_t n) {
  return invalid_argument(std::string(name) + ": face " + std::to_string(f) + " refers to vertex " + std::to_string(id) +
                          ", but the mesh has " + std::to_string(n) + " vertices");
}

// A binary PLY's soup: its faces are the mesh's triangles already (ply_binary.h), checked in
// place and moved, not copied (a 200K-vertex scan's 4.8 MB of fresh pages fewer). The same
// checks, in the same order and with the same messages, as for any other soup below.
Result<TriangleMesh> soup_to_mesh(PolygonSoup& soup, std::string_view name) {
  const std::string where(name);
  if (soup.positions.empty()) return invalid_argument(where + ": no vertices");
  if (soup.faces.empty()) return invalid_argument(where + ": no faces (a point cloud cannot be matched)");
  if (soup.first_non_triangle) {
    const auto [f, size] = *soup.first_non_triangle;
    return invalid_argument(where + ": face " + std::to_string(f) + " has " + std::to_string(size) +
                            " vertices; only triangle meshes are supported");
  }
  const std::size_t n = soup.positions.size();
  for (std::size_t f = 0; f < soup.faces.size(); ++f) {
    for (const std::uint32_t id : soup.faces[f]) {
      // As the file's signed 32-bit id (a negative one is at least 2^31 here).
      if (id >= n) return bad_face_id(name, f, static_cast<std::int32_t>(id), n);
    }
  }
  TriangleMesh mesh;
  mesh.positions = std::move(soup.positions);
  mesh.triangles = std::move(soup.faces);
  if (Status s = check_mesh(mesh, name); !s) return s.error();
  return mesh;
}

template <typename Soup>  // SoupImporter: positions, faces, first_non_triangle
Result<TriangleMesh> soup_to_mesh(Soup& soup, std::string_view name) {
  const std::string where(name);
  if (soup.positions.empty()) return invalid_argument(where + ": no vertices");
  if (soup.faces.empty()) return invalid_argument(where + ": no faces (a point cloud cannot be matched)");
  TriangleMesh mesh;
  mesh.positions = std::move(soup.positions);
  mesh.triangles.reserve(soup.faces.size());
  const auto n = static_cast<long long>(mesh.positions.size());
  if (soup.first_non_triangle) {
    const auto [f, size] = *soup.first_non_triangle;
    return invalid_argument(where + ": face " + std::to_string(f) + " has " + std::to_string(size) +
                            " vertices; only triangle meshes are supported");
  }
  for (std::size_t f = 0; f < soup.faces.size(); ++f) {
    const auto& face = soup.faces[f];
    Triangle t{};
    for (int c = 0; c < 3; ++c) {
      const long long id = face[static_cast<std::size_t>(c)];
      if (id < 0 || id >= n) return bad_face_id(name, f, id, static_cast<std::size_t>(n));
      t[static_cast<std::size_t>(c)] = static_cast<std::uint32_t>(id);
    }
    mesh.triangles.push_back(t);
  }
  if (Status s = check_mesh(mesh, name); !s) return s.error();
  return mesh;
}

}  // namespace

Result<MeshFormat> mesh_format_from_name(std::string_view name) {
  std::string s = lower(name);
  if (!s.empty() && s.front() == '.') s.erase(0, 1);
  if (s == "off") return MeshFormat::kOff;
  if (s == "obj") return MeshFormat::kObj;
  if (s == "ply") return MeshFormat::kPly;
  if (s == "stl" || s == "stla" || s == "stlb") return MeshFormat::kStl;
  return invalid_argument("unknown mesh format '" + std::string(name) +
                          "' (expected off, obj, ply or stl)");
}

const char* mesh_format_extension(MeshFormat format) {
  switch (format) {
    case MeshFormat::kOff: return "off";
    case MeshFormat::kObj: return "obj";
    case MeshFormat::kPly: return "ply";
    case MeshFormat::kStl: return "stl";
  }
  return "off";
}

Status check_mesh(const TriangleMesh& mesh, std::string_view source_name) {
  const std::string where(source_name);
  if (mesh.positions.empty()) return invalid_argument(where + ": no vertices");
  if (mesh.triangles.empty()) return invalid_argument(where + ": no faces (a point cloud cannot be matched)");
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    for (double x : mesh.positions[v]) {
      if (!std::isfinite(x)) {
        return invalid_argument(where + ": vertex " + std::to_string(v) +
                                " has a non-finite coordinate");
      }
    }
  }
  const std::size_t n = mesh.positions.size();
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const Triangle& t = mesh.triangles[f];
    for (std::uint32_t id : t) {
      if (id >= n) {
        return invalid_argument(where + ": face " + std::to_string(f) + " refers to vertex " +
                                std::to_string(id) + ", but the mesh has " + std::to_string(n) +
                                " vertices");
      }
    }
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
      return invalid_argument(where + ": face " + std::to_string(f) + " repeats vertex " +
                              std::to_string(t[0] == t[1] || t[0] == t[2] ? t[0] : t[1]));
    }
  }
  return Ok{};
}

Result<TriangleMesh> read_mesh_from_memory(std::string_view bytes, MeshFormat format,
                                           std::string_view source_name) {
  silence_openmesh();
  if (bytes.empty()) return invalid_argument(std::string(source_name) + ": empty file");
  SoupImporter soup(bytes.size());
  OpenMesh::IO::Options opt;
  // Binary or ASCII is decided here from the content: the PLY header says it, a binary OFF
  // says "OFF BINARY", a binary STL's size is 84 + 50 x its face count.
  bool binary = false;
  std::string extension = mesh_format_extension(format);
  switch (format) {
    case MeshFormat::kPly: {
      const auto header = bytes.substr(0, std::min<std::size_t>(bytes.size(), 512));
      binary = header.find("format binary") != std::string_view::npos;
      if (Status s = check_ply_layout(bytes, source_name); !s) return s.error();
      // The layout scanners write is read directly (ply_binary.h); anything else by OpenMesh.
      if (binary) {
        if (auto direct = read_binary_ply(bytes, source_name)) {
          if (!*direct) return direct->error();
          return soup_to_mesh(**direct, source_name);
        }
      }
      break;
    }
    case MeshFormat::kOff: {
      const auto eol = bytes.find('\n');
      if (bytes.substr(0, eol).find("BINARY") != std::string_view::npos) {
        return invalid_argument(std::string(source_name) +
                                ": binary OFF is not supported (use ASCII OFF, or binary PLY or STL)");
      }
      if (Status s = check_off_layout(bytes, source_name); !s) return s.error();
      break;
    }
    case MeshFormat::kStl:
      binary = looks_binary_stl(bytes);
      extension = binary ? "stlb" : "stla";
      break;
    case MeshFormat::kObj:
      if (Status s = check_obj_layout(bytes, source_name); !s) return s.error();
      break;
  }
  if (binary) opt += OpenMesh::IO::Options::Binary;
  if (!binary) {
    std::string_view body = bytes;
    if (format == MeshFormat::kPly) {
      const auto end = bytes.find("end_header");
      body = end == std::string_view::npos ? std::string_view{} : bytes.substr(end);
    }
    if (const auto line = line_with_non_finite_number(body)) {
      return invalid_argument(std::string(source_name) + ": line " + std::to_string(*line) +
                              " has a non-finite coordinate (nan or inf)");
    }
  }
  bool ok = false;
  try {
    if (format == MeshFormat::kOff) {
      // What the manager does around a module's read, on a reader of this parse's own, from
      // the bytes in place (the ASCII reader only reads forward).
      ViewStreamBuffer view(bytes);
      std::istream in(&view);
      auto* reader = off_readers().acquire();
      struct Release {
        OpenMesh::IO::_OFFReader_* r;
        ~Release() { off_readers().release(r); }
      } release{reader};
      soup.prepare();
      ok = reader->read(in, soup, opt);
      soup.finish();
    } else {
      std::istringstream in(std::string(bytes), std::ios::in | std::ios::binary);
      const std::lock_guard<std::mutex> lock(openmesh_io_mutex());
      ok = OpenMesh::IO::IOManager().read(in, extension, soup, opt);
    }
  } catch (const TooManyElements& e) {
    return invalid_argument(std::string(source_name) + ": corrupt header: " + e.what);
  } catch (const std::bad_alloc&) {
    return Error{ErrorCode::kResourceExhausted,
                 std::string(source_name) + ": not enough memory to parse the file"};
  } catch (const std::exception& e) {
    return invalid_argument(std::string(source_name) + ": cannot parse as " +
                            mesh_format_extension(format) + ": " + e.what());
  }
  if (!ok && soup.positions.empty()) {
    return invalid_argument(std::string(source_name) + ": cannot parse as " +
                            mesh_format_extension(format) + " (corrupt or truncated file)");
  }
  if (!ok) {
    return invalid_argument(std::string(source_name) + ": " + mesh_format_extension(format) +
                            " reader stopped early (truncated or corrupt file)");
  }
  return soup_to_mesh(soup, source_name);
}

Result<TriangleMesh> read_mesh(const std::filesystem::path& path) {
  const std::string name = path.string();
  auto format = mesh_format_from_name(path.extension().string());
  if (!format) return invalid_argument(name + ": " + format.error().message);
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return Error{ErrorCode::kNotFound, name + ": no such file"};
  if (std::filesystem::is_directory(path, ec)) return invalid_argument(name + ": is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{ErrorCode::kIo, name + ": cannot open for reading"};
  // One read of the whole file into a string of its size (half the time of streaming it
  // through a stringstream on a 3 MB mesh); a file that changes size meanwhile is read as far
  // as it goes.
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) return Error{ErrorCode::kIo, name + ": cannot read its size: " + ec.message()};
  std::string bytes(static_cast<std::size_t>(size), '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (in.bad()) return Error{ErrorCode::kIo, name + ": read error"};
  bytes.resize(static_cast<std::size_t>(in.gcount()));
  return read_mesh_from_memory(bytes, *format, name);
}

namespace {

// Builds an OpenMesh triangle mesh (faces a half-edge mesh cannot hold are an error) and
// writes it; `colours`, when not empty, become per-vertex colours.
Status write_through_openmesh(const TriangleMesh& mesh, std::span<const Rgb> colours,
                              const std::filesystem::path& path, bool binary) {
  silence_openmesh();
  if (Status s = check_mesh(mesh, path.string()); !s) return s;
  auto format = mesh_format_from_name(path.extension().string());
  if (!format) return format.error();
  OpenMesh::TriMesh_ArrayKernelT<> om;
  if (!colours.empty()) om.request_vertex_colors();
  std::vector<OpenMesh::VertexHandle> handles;
  handles.reserve(mesh.n_vertices());
  for (std::size_t v = 0; v < mesh.n_vertices(); ++v) {
    const Vec3& p = mesh.positions[v];
    handles.push_back(om.add_vertex(OpenMesh::Vec3f(static_cast<float>(p[0]), static_cast<float>(p[1]),
                                                    static_cast<float>(p[2]))));
    if (!colours.empty()) om.set_color(handles.back(), OpenMesh::Vec3uc(colours[v].r, colours[v].g, colours[v].b));
  }
  // Faces a half-edge mesh cannot hold (non-manifold) are refused by OpenMesh; writing such a
  // mesh would silently drop faces, so it is an error.
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const Triangle& t = mesh.triangles[f];
    auto fh = om.add_face(handles[t[0]], handles[t[1]], handles[t[2]]);
    if (!fh.is_valid()) {
      return invalid_argument(path.string() + ": face " + std::to_string(f) +
                              " is non-manifold; the writer cannot store it");
    }
  }
  OpenMesh::IO::Options opt;
  if (binary) opt += OpenMesh::IO::Options::Binary;
  if (!colours.empty()) opt += OpenMesh::IO::Options::VertexColor;
  bool ok = false;
  try {
    const std::lock_guard<std::mutex> lock(openmesh_io_mutex());
    ok = OpenMesh::IO::write_mesh(om, path.string(), opt, 10);
  } catch (const std::exception& e) {
    return Error{ErrorCode::kIo, path.string() + ": " + e.what()};
  }
  if (!ok) return Error{ErrorCode::kIo, path.string() + ": cannot write"};
  return Ok{};
}

}  // namespace

Status write_mesh(const TriangleMesh& mesh, const std::filesystem::path& path, bool binary) {
  return write_through_openmesh(mesh, {}, path, binary);
}

Status write_coloured_ply(const TriangleMesh& mesh, std::span<const Rgb> colours,
                          const std::filesystem::path& path, bool binary) {
  if (colours.size() != mesh.n_vertices()) {
    return invalid_argument(path.string() + ": " + std::to_string(colours.size()) + " colours for " +
                            std::to_string(mesh.n_vertices()) + " vertices");
  }
  auto format = mesh_format_from_name(path.extension().string());
  if (!format || *format != MeshFormat::kPly) return invalid_argument(path.string() + ": coloured meshes are written as .ply");
  return write_through_openmesh(mesh, colours, path, binary);
}

std::string mesh_to_off_text(const TriangleMesh& mesh) {
  std::ostringstream s;
  s << "OFF\n" << mesh.n_vertices() << ' ' << mesh.n_faces() << " 0\n";
  s.precision(9);
  for (const Vec3& p : mesh.positions) s << p[0] << ' ' << p[1] << ' ' << p[2] << '\n';
  for (const Triangle& t : mesh.triangles) s << "3 " << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
  return s.str();
}

}  // namespace isocorr
