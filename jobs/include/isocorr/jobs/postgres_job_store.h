// The shared-queue JobStore: PostgreSQL through libpq. Every daemon given the same database is a
// worker of one service: jobs, results, event logs and meshes live in the database; a free
// worker claims the next job itself (SELECT ... FOR UPDATE SKIP LOCKED, by priority, fair start
// tag and order) and holds it by a lease it renews; LISTEN/NOTIFY wakes idle workers and
// watchers (the tables stay the truth: missing a notification costs a poll interval, no more).
// The schema is created and migrated by the daemon (table isocorr_schema: one row per applied
// version, applied under an advisory lock so that daemons starting together migrate once).
// Every statement is parameterised. Rows hold the protocol's bytes (job_conversion.h), as in the
// SQLite store.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "isocorr/jobs/job_store.h"
#include "isocorr/jobs/mesh_store.h"
#include "isocorr/jobs/pg_connection.h"

namespace isocorr::jobs {

struct PostgresStoreOptions {
  std::size_t connections = 4;  // the pool's size (the daemon: workers + 4)
};

class PostgresJobStore final : public JobStore, public SharedQueue, public MeshDatabase {
 public:
  // Connects (`uri`: postgresql://USER:PASSWORD@HOST:PORT/DB or libpq's key=value form) and
  // migrates the schema to this version. kUnavailable when the database cannot be reached, kIo
  // when the migration fails; messages show the URI with its password blanked.
  static Result<std::unique_ptr<PostgresJobStore>> open(const std::string& uri, PostgresStoreOptions options = {});
  ~PostgresJobStore() override;

  // The schema version this build migrates to.
  static int schema_version();
  const std::string& redacted_uri() const { return pool_->redacted_uri(); }

  // JobStore.
  Status save(const StoredJob& job) override;
  Status remove(const std::string& job_id) override;
  // Every stored job (finished ones too), in submission order.
  Result<std::vector<StoredJob>> load_all(std::vector<std::string>* skipped) override;
  Result<std::size_t> apply_retention(double max_age_seconds, std::uint64_t max_bytes) override;
  // The database's id, drawn by the first daemon and shared by all: the prefix of every job id.
  Result<std::string> server_id() override;
  Result<std::uint64_t> next_order() override;
  bool persistent() const override { return true; }
  SharedQueue* shared_queue() override { return this; }

  // SharedQueue.
  Result<std::uint64_t> allocate_order() override;
  Result<Enqueued> enqueue(StoredJob& job, double weight, std::size_t queue_size, std::size_t max_per_client) override;
  Result<std::optional<StoredJob>> claim(const std::string& worker, double lease_seconds) override;
  Result<LeaseCheck> renew(const std::string& worker, const std::vector<std::string>& job_ids,
                           double lease_seconds) override;
  Result<bool> finish(const std::string& worker, const StoredJob& job) override;
  Result<bool> finish_queued(const StoredJob& job) override;
  Status release(const std::string& worker, const std::string& job_id) override;
  Result<bool> request_cancel(const std::string& job_id) override;
  Result<std::optional<StoredJob>> load(const std::string& job_id) override;
  Result<std::vector<JobSnapshot>> list(std::size_t limit, const std::string& owner) override;
  Result<std::uint32_t> queue_position(const std::string& job_id) override;
  Result<SharedQueueCounts> counts() override;
  Result<std::uint64_t> append_events(const std::string& job_id, const std::vector<JobEvent>& events) override;
  Result<std::vector<std::pair<std::uint64_t, JobEvent>>> events_after(const std::string& job_id, std::uint64_t cursor,
                                                                       std::shared_ptr<const JobSpec> spec) override;
  void start_notifications(std::function<void()> on_jobs, std::function<void(const std::string&)> on_events) override;
  void stop_notifications() override;

  // MeshDatabase.
  Status put_mesh(const StoredMesh& mesh, std::string_view bytes, const std::string& owner) override;
  Result<std::optional<StoredMesh>> find_mesh(const std::string& id) override;
  Status add_mesh_owner(const std::string& id, const std::string& owner) override;
  Result<bool> mesh_owned_by(const std::string& id, const std::string& owner) override;
  Result<std::string> mesh_bytes(const std::string& id) override;

  // Drops every table of the schema (tests: a fresh database per test). Irreversible.
  Status drop_everything_for_tests();

 private:
  explicit PostgresJobStore(std::unique_ptr<PgPool> pool) : pool_(std::move(pool)) {}
  Status migrate();
  void listen_loop(std::function<void()> on_jobs, std::function<void(const std::string&)> on_events);
  std::unique_ptr<PgPool> pool_;
  std::atomic<bool> listening_{false};
  std::thread listener_;
};

}  // namespace isocorr::jobs
