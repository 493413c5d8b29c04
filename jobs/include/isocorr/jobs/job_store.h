// The durable record of jobs, as the job layer needs it: a job is committed (request, options,
// mesh references) before its id is returned, its state is updated as it runs, and its result
// is stored when it ends, so a restart after a crash finds every accepted job again. An
// interface: SqliteJobStore (sqlite_job_store.h) is the daemon's; nothing here names a
// database. Implementations are thread-safe (the manager calls them from several threads,
// never under its own lock).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "isocorr/jobs/fair_share.h"
#include "isocorr/jobs/job.h"
#include "isocorr/util/status.h"

namespace isocorr::jobs {

struct StoredJob {
  std::uint64_t order = 0;  // submission order
  JobSnapshot job;          // as last saved (state, timestamps, result or error; its spec)
  // Whose share it counts against (the JobManager's quota key: "client:NAME", "peer:HOST"; ""
  // for a job stored before clients were kept) and its place in the fair order (fair_share.h).
  std::string client;
  FairTag fair;
};

class JobStore {
 public:
  virtual ~JobStore() = default;

  // Inserts or replaces a job (by job.job.id); durable when this returns. kIo when the store refuses.
  virtual Status save(const StoredJob& job) = 0;
  // Forgets a job (one that was saved but then not accepted). kIo when the store refuses.
  virtual Status remove(const std::string& job_id) = 0;
  // Every stored job, in submission order. Entries that do not parse are skipped and named in
  // `skipped` (quarantined: removed from the store after the caller logs them). kIo when the
  // store cannot be read.
  virtual Result<std::vector<StoredJob>> load_all(std::vector<std::string>* skipped) = 0;
  // Forgets finished jobs older than `max_age_seconds` and, oldest first, beyond `max_bytes` of
  // stored results; returns how many were dropped.
  virtual Result<std::size_t> apply_retention(double max_age_seconds, std::uint64_t max_bytes) = 0;
  // This server's identity, the prefix of its job ids: the id kept with the jobs, or on the
  // first call for a new store a random one (random_server_id), kept before it is returned, so
  // the same store keeps its id across restarts and two stores never share one. A store that
  // keeps nothing makes one per process. kIo when the store refuses.
  virtual Result<std::string> server_id() = 0;
  // The lowest submission order no job of this store has had, counting jobs since forgotten by
  // retention (their ids are never given out again). 1 for a new store.
  virtual Result<std::uint64_t> next_order() = 0;
  // false: a store that keeps nothing (tests, benchmarks).
  virtual bool persistent() const = 0;
};

// A fresh server id: "isocorr-" and 12 random hexadecimal digits (48 bits from OpenSSL's
// generator), a DNS label. Two servers drawing ids collide with probability ~2^-48.
std::string random_server_id();

}  // namespace isocorr::jobs
