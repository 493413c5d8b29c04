#include "isocorr/jobs/mesh_store.h"

#include <fstream>
#include <sstream>

namespace isocorr::jobs {

MeshStore::MeshStore(std::filesystem::path data_dir, MeshLimits limits, std::vector<std::string>* log)
    : limits_(limits) {
  if (data_dir.empty()) return;
  dir_ = data_dir / "meshes";
  quarantine_ = data_dir / "quarantine";
  std::filesystem::create_directories(dir_);
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dir_, ec)) {
    const std::string stem = entry.path().stem().string();
    if (entry.path().extension() == ".owners") continue;  // read with its mesh below
    auto format = mesh_format_from_name(entry.path().extension().string());
    const bool hex = stem.size() == 64 && stem.find_first_not_of("0123456789abcdef") == std::string::npos;
    if (!entry.is_regular_file() || !hex || !format) {
      std::filesystem::create_directories(quarantine_, ec);
      std::filesystem::rename(entry.path(), quarantine_ / entry.path().filename(), ec);
      if (log) log->push_back("mesh store: " + entry.path().filename().string() + " is not a stored mesh; moved to quarantine");
      continue;
    }
    StoredMesh m{"sha256:" + stem, *format, static_cast<std::size_t>(entry.file_size(ec)), 0, 0};
    index_.emplace(m.id, m);
    std::ifstream owners(dir_ / (stem + ".owners"));
    for (std::string line; std::getline(owners, line);) {
      if (!line.empty()) owners_[m.id].insert(line);
    }
  }
}

MeshStore::MeshStore(MeshDatabase& database, MeshLimits limits) : database_(&database), limits_(limits) {}

std::filesystem::path MeshStore::file_of(const StoredMesh& m) const {
  return dir_ / (m.id.substr(7) + "." + mesh_format_extension(m.format));
}

Status MeshStore::check_limits(const TriangleMesh& mesh, std::string_view name) const {
  if (mesh.n_vertices() > limits_.max_vertices) {
    return Error{ErrorCode::kResourceExhausted, std::string(name) + ": " + std::to_string(mesh.n_vertices()) +
                                                    " vertices, above the server's limit of " +
                                                    std::to_string(limits_.max_vertices)};
  }
  if (mesh.n_faces() > limits_.max_faces) {
    return Error{ErrorCode::kResourceExhausted, std::string(name) + ": " + std::to_string(mesh.n_faces()) +
                                                    " faces, above the server's limit of " +
                                                    std::to_string(limits_.max_faces)};
  }
  return Ok{};
}

void MeshStore::add_owner(const StoredMesh& m, const std::string& owner) {
  // Caller holds mutex_.
  if (!owners_[m.id].insert(owner).second) return;
  if (database_) {
    (void)database_->add_mesh_owner(m.id, owner);  // put_mesh stored the row first
    return;
  }
  if (dir_.empty()) return;
  std::ofstream out(dir_ / (m.id.substr(7) + ".owners"), std::ios::app);
  out << owner << '\n';
}

Result<StoredMesh> MeshStore::find_for(const std::string& id, const std::string& owner) const {
  auto m = find(id);
  if (!m || owner.empty()) return m;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    auto it = owners_.find(id);
    if (it != owners_.end() && it->second.count(owner)) return m;
  }
  // Another daemon of the shared database may have stored it for this owner.
  if (database_) {
    auto owned = database_->mesh_owned_by(id, owner);
    if (!owned) return owned.error();
    if (*owned) {
      const std::lock_guard<std::mutex> lock(mutex_);
      owners_[id].insert(owner);
      return m;
    }
  }
  return Error{ErrorCode::kNotFound, "unknown mesh '" + id.substr(0, 80) + "'"};
}

Result<std::pair<StoredMesh, bool>> MeshStore::put(std::string_view bytes, MeshFormat format, std::string_view name,
                                                   const std::string& owner, const std::string& sha256_hex) {
  if (bytes.size() > limits_.max_bytes) {
    return Error{ErrorCode::kResourceExhausted, std::string(name) + ": " + std::to_string(bytes.size()) +
                                                    " bytes, above the server's limit of " +
                                                    std::to_string(limits_.max_bytes)};
  }
  const std::string id = sha256_hex.empty() ? mesh_id_of(bytes) : "sha256:" + sha256_hex;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    // Stored meshes are not parsed again, except once after a restart to learn their size.
    if (auto it = index_.find(id); it != index_.end() && it->second.vertices > 0) {
      const bool known = owners_[id].count(owner) > 0 || owner.empty();
      // (With a shared database, owners_ holds what this daemon has seen: another daemon's
      // upload by the same owner shows as not yet stored, which is harmless.)
      add_owner(it->second, owner);
      return std::make_pair(it->second, known);
    }
  }
  auto mesh = read_mesh_from_memory(bytes, format, name);
  if (!mesh) return mesh.error();
  if (Status s = check_limits(*mesh, name); !s) return s.error();
  StoredMesh entry{id, format, bytes.size(), mesh->n_vertices(), mesh->n_faces()};
  if (database_) {
    if (Status s = database_->put_mesh(entry, bytes, owner); !s) return s.error();
  } else if (!dir_.empty()) {
    const auto path = file_of(entry);
    // A name of this call's own: concurrent puts of the same bytes each write their own file and
    // the renames (atomic, same contents) replace one another.
    const auto temporary = path.string() + "." + std::to_string(next_temporary_.fetch_add(1)) + ".part";
    {
      std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
      out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
      if (!out) return Error{ErrorCode::kIo, "cannot store mesh " + id};
    }
    std::error_code ec;
    std::filesystem::rename(temporary, path, ec);
    if (ec) {
      std::filesystem::remove(temporary, ec);
      return Error{ErrorCode::kIo, "cannot store mesh " + id + ": " + ec.message()};
    }
  }
  const std::lock_guard<std::mutex> lock(mutex_);
  if (dir_.empty() && !database_) memory_.emplace(id, std::string(bytes));
  const auto [it, inserted] = index_.emplace(id, entry);
  if (!inserted && it->second.vertices == 0) it->second = entry;  // indexed from disk: now sized
  // Another call may have stored the same bytes meanwhile; "already stored" stays per owner.
  const bool known = !inserted && (owner.empty() || owners_[id].count(owner) > 0);
  add_owner(it->second, owner);
  return std::make_pair(it->second, known);
}

Result<StoredMesh> MeshStore::find(const std::string& id) const {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    auto it = index_.find(id);
    if (it != index_.end()) return it->second;
  }
  if (database_) {
    auto found = database_->find_mesh(id);
    if (!found) return found.error();
    if (*found) {
      const std::lock_guard<std::mutex> lock(mutex_);
      return index_.emplace(id, **found).first->second;
    }
  }
  return Error{ErrorCode::kNotFound, "unknown mesh '" + id.substr(0, 80) + "'"};
}

Result<TriangleMesh> MeshStore::load(const std::string& id) const {
  auto entry = find(id);
  if (!entry) return entry.error();
  std::string bytes;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (auto it = memory_.find(id); it != memory_.end()) bytes = it->second;
  }
  if (bytes.empty() && database_) {
    auto stored = database_->mesh_bytes(id);
    if (!stored) return stored.error();
    bytes = std::move(*stored);
    if (mesh_id_of(bytes) != id) {
      return Error{ErrorCode::kNotFound, "stored mesh " + id + " is damaged in the database; upload it again"};
    }
  } else if (bytes.empty()) {
    std::ifstream in(file_of(*entry), std::ios::binary);
    if (!in) return Error{ErrorCode::kIo, "stored mesh " + id + " cannot be read"};
    std::ostringstream buffer;
    buffer << in.rdbuf();
    bytes = buffer.str();
    if (mesh_id_of(bytes) != id) {
      // Damaged on disk (truncated, overwritten): never use it, keep it for inspection.
      std::error_code ec;
      std::filesystem::create_directories(quarantine_, ec);
      std::filesystem::rename(file_of(*entry), quarantine_ / file_of(*entry).filename(), ec);
      const std::lock_guard<std::mutex> lock(mutex_);
      index_.erase(id);
      return Error{ErrorCode::kNotFound, "stored mesh " + id + " was damaged on disk and is quarantined; upload it again"};
    }
  }
  auto mesh = read_mesh_from_memory(bytes, entry->format, id);
  if (mesh && entry->vertices == 0) {
    // Indexed from disk at start-up: its size is known from now on (memory estimates).
    const std::lock_guard<std::mutex> lock(mutex_);
    if (auto it = index_.find(id); it != index_.end()) {
      it->second.vertices = mesh->n_vertices();
      it->second.faces = mesh->n_faces();
    }
  }
  return mesh;
}

}  // namespace isocorr::jobs
