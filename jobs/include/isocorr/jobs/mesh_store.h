// Meshes stored by the SHA-256 of their bytes: the same bytes are stored and parsed once.
// Files live in DATA_DIR/meshes/<hex>.<format>; their names come from the hash alone, never
// from anything a client sent.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <mutex>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "isocorr/mesh/mesh.h"
#include "isocorr/mesh/mesh_io.h"
#include "isocorr/mesh_id.h"
#include "isocorr/util/status.h"

namespace isocorr::jobs {


struct StoredMesh {
  std::string id;
  MeshFormat format = MeshFormat::kOff;
  std::size_t size_bytes = 0;
  std::size_t vertices = 0, faces = 0;
};

struct MeshLimits {
  std::size_t max_bytes = 512u << 20;
  std::size_t max_vertices = 2'000'000;
  std::size_t max_faces = 4'000'000;
};

// Where a MeshStore keeps meshes when several daemons share them (PostgresJobStore): rows by
// content hash instead of files, so that an upload to any daemon is seen by all. Thread-safe;
// kIo when the database refuses.
class MeshDatabase {
 public:
  virtual ~MeshDatabase() = default;
  // Stores `bytes` under mesh.id (once: the same id is the same bytes) and lets `owner` use it.
  virtual Status put_mesh(const StoredMesh& mesh, std::string_view bytes, const std::string& owner) = 0;
  // The entry of a stored id; nullopt when unknown.
  virtual Result<std::optional<StoredMesh>> find_mesh(const std::string& id) = 0;
  virtual Status add_mesh_owner(const std::string& id, const std::string& owner) = 0;
  virtual Result<bool> mesh_owned_by(const std::string& id, const std::string& owner) = 0;
  // The stored bytes; kNotFound for an unknown id.
  virtual Result<std::string> mesh_bytes(const std::string& id) = 0;
};

class MeshStore {
 public:
  // Meshes in `database` (shared by every daemon on it); nothing on disk. The same checks,
  // limits and owners as with files.
  MeshStore(MeshDatabase& database, MeshLimits limits);
  // Uses (and creates) DATA_DIR/meshes and indexes the meshes already there (names that are not
  // "<64 hex>.<format>" are moved to DATA_DIR/quarantine and listed in `log`); an empty
  // data_dir keeps meshes in memory only.
  MeshStore(std::filesystem::path data_dir, MeshLimits limits, std::vector<std::string>* log = nullptr);

  // Parses and checks the bytes (kInvalidArgument naming the problem, kResourceExhausted
  // past a limit), then stores them. Returns the entry and whether it was already stored.
  // `owner` (a client name; "" without authentication) may use the mesh from then on; the
  // "already stored" answer is only true when this owner had stored it before. `sha256_hex`: the
  // bytes' hash when the caller already has it (an upload hashed on the way), else computed.
  Result<std::pair<StoredMesh, bool>> put(std::string_view bytes, MeshFormat format, std::string_view name,
                                          const std::string& owner = "", const std::string& sha256_hex = "");

  // The parsed mesh of a stored id; kNotFound for an unknown id. A stored file whose bytes no
  // longer hash to its id is moved to quarantine and reported as kNotFound.
  Result<TriangleMesh> load(const std::string& id) const;
  Result<StoredMesh> find(const std::string& id) const;
  // find() for one client: kNotFound unless `owner` stored the mesh (owner "" sees all).
  Result<StoredMesh> find_for(const std::string& id, const std::string& owner) const;

 private:
  Status check_limits(const TriangleMesh& mesh, std::string_view name) const;
  std::filesystem::path file_of(const StoredMesh& m) const;
  MeshDatabase* database_ = nullptr;  // the shared meshes, or null: files in dir_ (or memory)
  std::filesystem::path dir_, quarantine_;
  MeshLimits limits_;
  std::atomic<std::uint64_t> next_temporary_{0};
  mutable std::mutex mutex_;
  mutable std::map<std::string, StoredMesh> index_;  // load() forgets quarantined entries
  std::map<std::string, std::string> memory_;  // bytes, when there is no data directory
  // Owners per mesh id, kept in <hex>.owners beside the mesh (names come from the server's
  // token file, never from a request).
  mutable std::map<std::string, std::set<std::string>> owners_;
  void add_owner(const StoredMesh& m, const std::string& owner);
};

}  // namespace isocorr::jobs
