// Uploads in progress: each spooled to a file in DATA_DIR/spool as its chunks arrive (memory
// holds one chunk, not the mesh), hashed on the way, bounded together by their declared sizes,
// and dropped when idle too long. A finished upload is read back once, to be parsed and stored.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>

#include "isocorr/mesh_id.h"
#include "isocorr/util/status.h"

namespace isocorr::server {

struct UploadLimits {
  std::size_t max_bytes_in_flight = std::size_t{512} << 20;  // declared sizes of uploads in progress
  std::chrono::milliseconds idle_timeout{60000};             // no chunk for this long: dropped
};

class UploadSpool;

// One upload being received. Releases its share of the bound and its spool file when it goes.
class Upload {
 public:
  ~Upload();
  Upload(const Upload&) = delete;
  Upload& operator=(const Upload&) = delete;
  // Appends a chunk to the spool file and the hash. kIo when the disk refuses. O(chunk).
  Status append(std::string_view chunk);
  std::size_t received() const { return received_; }
  // The SHA-256 (hex) of all appended bytes; call once, at the end.
  std::string sha256_hex() { return hash_.hex(); }
  // All appended bytes, read back from the spool. kIo when they cannot be read. O(bytes).
  Result<std::string> bytes();
  // The watchdog dropped it (idle longer than the limit).
  bool timed_out() const;

 private:
  friend class UploadSpool;
  Upload(UploadSpool& spool, std::uint64_t id, std::size_t declared, std::filesystem::path file);
  UploadSpool& spool_;
  std::uint64_t id_;
  std::size_t declared_;
  std::filesystem::path file_;  // empty: kept in memory_ (a spool without a directory)
  std::ofstream out_;
  std::string memory_;
  std::size_t received_ = 0;
  Sha256 hash_;
};

class UploadSpool {
 public:
  // `dir` empty: uploads are kept in memory (tests, benchmarks). Files left in `dir` by an
  // earlier process are removed.
  UploadSpool(std::filesystem::path dir, UploadLimits limits);
  ~UploadSpool();
  UploadSpool(const UploadSpool&) = delete;
  UploadSpool& operator=(const UploadSpool&) = delete;

  // Admits an upload of `declared` bytes; `drop` is called (from the watchdog thread) when it is
  // idle for longer than the limit. kResourceExhausted, naming the bound, when the declared sizes
  // of the uploads in progress would exceed it; kIo when the spool file cannot be created.
  Result<std::unique_ptr<Upload>> begin(std::size_t declared, std::function<void()> drop);
  std::size_t bytes_in_flight() const;
  const UploadLimits& limits() const { return limits_; }

 private:
  friend class Upload;
  void touch(std::uint64_t id);
  void end(std::uint64_t id, std::size_t declared);
  void watch_idle();

  struct Active {
    std::chrono::steady_clock::time_point last;
    std::function<void()> drop;
    bool dropped = false;
  };
  const std::filesystem::path dir_;
  const UploadLimits limits_;
  mutable std::mutex mutex_;              // guards everything below
  std::condition_variable wake_;
  std::map<std::uint64_t, Active> active_;
  std::size_t in_flight_ = 0;
  std::uint64_t next_id_ = 1;
  bool stopping_ = false;
  std::thread watchdog_;                  // drops idle uploads; started last, joined first
};

}  // namespace isocorr::server
