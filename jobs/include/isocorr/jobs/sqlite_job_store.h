// The daemon's JobStore: an SQLite database in WAL mode, DATA_DIR/jobs.sqlite3. Rows are the
// protocol's Job and SubmitJobRequest bytes (job_conversion.h), so a database written by an
// older daemon loads in a newer one.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "isocorr/jobs/job_store.h"

struct sqlite3;

namespace isocorr::jobs {

class SqliteJobStore final : public JobStore {
 public:
  // Opens (creating) DATA_DIR/jobs.sqlite3, WAL mode, and checks its integrity. A damaged or
  // foreign file is kInvalidArgument naming the file and what is wrong (the daemon then refuses
  // to start with that message instead of crash-looping). An empty path gives a store that keeps
  // nothing (tests and benchmarks).
  static Result<std::unique_ptr<SqliteJobStore>> open(const std::filesystem::path& data_dir);
  ~SqliteJobStore() override;
  SqliteJobStore(const SqliteJobStore&) = delete;
  SqliteJobStore& operator=(const SqliteJobStore&) = delete;

  // Durable when it returns: WAL with synchronous=NORMAL survives a process crash.
  Status save(const StoredJob& job) override;
  Status remove(const std::string& job_id) override;
  Result<std::vector<StoredJob>> load_all(std::vector<std::string>* skipped) override;
  Result<std::size_t> apply_retention(double max_age_seconds, std::uint64_t max_bytes) override;
  Result<std::string> server_id() override;
  Result<std::uint64_t> next_order() override;
  bool persistent() const override { return db_ != nullptr; }

 private:
  SqliteJobStore() = default;
  Status exec(const char* sql);
  // The value stored under `key` in the meta table ("" when none); caller holds mutex_.
  Result<std::string> meta(const char* key);
  Status set_meta(const char* key, const std::string& value);  // caller holds mutex_
  Result<std::uint64_t> next_order_locked();                   // caller holds mutex_
  Status remember_next_order();                                // caller holds mutex_
  std::filesystem::path path_;
  sqlite3* db_ = nullptr;
  std::mutex mutex_;
  std::string memory_server_id_;  // the id of a store that keeps nothing; guarded by mutex_
};

}  // namespace isocorr::jobs
