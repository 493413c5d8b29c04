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

#include "isocorr/status.h"
#include "isocorr/v1/correspondence.pb.h"

struct sqlite3;

namespace isocorr::server {

namespace v1 = ::isocorr::v1;

struct StoredJob {
  std::uint64_t order = 0;          // submission order
  v1::Job job;                      // as last saved (state, timestamps, result or error)
  v1::SubmitJobRequest request;     // with mesh ids, never inline bytes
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
  Status save(std::uint64_t order, const v1::Job& job, const v1::SubmitJobRequest& request);
  // Every stored job, in submission order. Entries that do not parse are skipped and named in
  // `skipped` (quarantined: deleted from the table after the caller logs them).
  Result<std::vector<StoredJob>> load_all(std::vector<std::string>* skipped);
  // Forgets finished jobs older than `max_age_seconds` and, oldest first, beyond `max_bytes` of
  // stored results; returns how many were dropped.
  Result<std::size_t> apply_retention(double max_age_seconds, std::uint64_t max_bytes);
  bool persistent() const { return db_ != nullptr; }

 private:
  JobStore() = default;
  Status exec(const char* sql);
  std::filesystem::path path_;
  sqlite3* db_ = nullptr;
  std::mutex mutex_;
};

}  // namespace isocorr::server
