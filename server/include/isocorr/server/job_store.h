// The durable record of jobs: an SQLite database in WAL mode in the data directory. A job is
// committed (request, options, mesh references) before its id is returned, its state is
// updated as it runs, and its result is stored when it ends, so a restart after a crash finds
// every accepted job again.
#pragma once

#include <cstdint>
#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

#include "isocorr/server/job.h"
#include "isocorr/util/status.h"

struct sqlite3;

namespace isocorr::server {

struct StoredJob {
  std::uint64_t order = 0;  // submission order
  JobSnapshot job;          // as last saved (state, timestamps, result or error; its spec)
};

class JobStore {
 public:
  // Opens (creating) DATA_DIR/jobs.sqlite3, WAL mode, and checks its integrity. A damaged or
  // foreign file is kInvalidArgument naming the file and what is wrong (the daemon then refuses
  // to start with that message instead of crash-looping). An empty path gives a store that keeps
  // nothing (tests and benchmarks).
  static Result<std::unique_ptr<JobStore>> open(const std::filesystem::path& data_dir);
  ~JobStore();
  JobStore(const JobStore&) = delete;
  JobStore& operator=(const JobStore&) = delete;

  // Inserts or replaces a job (durable when this returns: WAL with synchronous=NORMAL survives a
  // process crash). kIo when the disk refuses.
  // Rows are the protocol's Job and SubmitJobRequest bytes (job_conversion.h).
  Status save(std::uint64_t order, const JobSnapshot& job);
  // Forgets a job (one that was saved but then not accepted). kIo when the disk refuses.
  Status remove(const std::string& job_id);
  // Every stored job, in submission order. Entries that do not parse are skipped and named in
  // `skipped` (quarantined: deleted from the table after the caller logs them).
  Result<std::vector<StoredJob>> load_all(std::vector<std::string>* skipped);
  // Forgets finished jobs older than `max_age_seconds` and, oldest first, beyond `max_bytes` of
  // stored results; returns how many were dropped.
  Result<std::size_t> apply_retention(double max_age_seconds, std::uint64_t max_bytes);
  bool persistent() const { return db_ != nullptr; }

  // This server's identity, the prefix of its job ids: the id stored in the database, or on the
  // first call for a new database a random one (`random_server_id`), stored before it is
  // returned, so the same data directory keeps its id across restarts and two data directories
  // never share one. A store that keeps nothing makes one per process. kIo when the disk refuses.
  Result<std::string> server_id();
  // The lowest submission order no job of this database has had, counting jobs since forgotten
  // by retention (their ids are never given out again). 1 for a new database.
  Result<std::uint64_t> next_order();

 private:
  JobStore() = default;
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

// A fresh server id: "isocorr-" and 12 random hexadecimal digits (48 bits from OpenSSL's
// generator), a DNS label. Two servers drawing ids collide with probability ~2^-48.
std::string random_server_id();

}  // namespace isocorr::server
