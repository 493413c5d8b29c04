#include "isocorr/jobs/sqlite_job_store.h"

#include "isocorr/jobs/job_conversion.h"

#include <sqlite3.h>

#include <algorithm>
#include <limits>
#include <chrono>
#include <cstdlib>

namespace isocorr::jobs {
namespace {

// Statement with automatic finalisation.
class Statement {
 public:
  Statement(sqlite3* db, const char* sql) { ok_ = sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr) == SQLITE_OK; }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  bool ok() const { return ok_; }
  sqlite3_stmt* get() { return stmt_; }

 private:
  sqlite3_stmt* stmt_ = nullptr;
  bool ok_ = false;
};

}  // namespace

Result<std::unique_ptr<SqliteJobStore>> SqliteJobStore::open(const std::filesystem::path& data_dir) {
  std::unique_ptr<SqliteJobStore> store(new SqliteJobStore());
  if (data_dir.empty()) return store;
  store->path_ = data_dir / "jobs.sqlite3";
  const std::string name = store->path_.string();
  if (sqlite3_open_v2(name.c_str(), &store->db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX,
                      nullptr) != SQLITE_OK) {
    std::string why = store->db_ ? sqlite3_errmsg(store->db_) : "cannot open";
    return invalid_argument(name + ": " + why);
  }
  sqlite3_busy_timeout(store->db_, 5000);
  // A damaged file fails here (not a database, malformed pages), never later mid-job.
  {
    Statement check(store->db_, "PRAGMA quick_check");
    if (!check.ok()) return invalid_argument(name + ": not a usable job database (" + sqlite3_errmsg(store->db_) + ")");
    while (sqlite3_step(check.get()) == SQLITE_ROW) {
      const auto* text = reinterpret_cast<const char*>(sqlite3_column_text(check.get(), 0));
      if (!text || std::string(text) != "ok") {
        return invalid_argument(name + ": the job database is damaged (" + std::string(text ? text : "?") +
                                "); move it away to start with an empty one");
      }
    }
  }
  for (const char* sql : {"PRAGMA journal_mode=WAL", "PRAGMA synchronous=NORMAL",
                          "CREATE TABLE IF NOT EXISTS jobs (id TEXT PRIMARY KEY, ord INTEGER NOT NULL, "
                          "state INTEGER NOT NULL, finished REAL NOT NULL DEFAULT 0, job BLOB NOT NULL, "
                          "request BLOB NOT NULL)",
                          "CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)"}) {
    if (Status s = store->exec(sql); !s) return invalid_argument(name + ": " + s.error().message);
  }
  // Databases of daemons before fair shares lack the client and its tags: added, with defaults
  // that put their jobs in submission order (start tag 0 for all, then ord).
  bool has_client = false;
  {
    Statement columns(store->db_, "PRAGMA table_info(jobs)");
    while (columns.ok() && sqlite3_step(columns.get()) == SQLITE_ROW) {
      const auto* column = reinterpret_cast<const char*>(sqlite3_column_text(columns.get(), 1));
      if (column && std::string(column) == "client") has_client = true;
    }
  }
  if (!has_client) {
    for (const char* sql : {"ALTER TABLE jobs ADD COLUMN client TEXT NOT NULL DEFAULT ''",
                            "ALTER TABLE jobs ADD COLUMN start_tag REAL NOT NULL DEFAULT 0",
                            "ALTER TABLE jobs ADD COLUMN finish_tag REAL NOT NULL DEFAULT 0"}) {
      if (Status s = store->exec(sql); !s) return invalid_argument(name + ": " + s.error().message);
    }
  }
  return store;
}

SqliteJobStore::~SqliteJobStore() {
  if (db_) sqlite3_close(db_);
}

Status SqliteJobStore::exec(const char* sql) {
  char* error = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &error) != SQLITE_OK) {
    std::string message = error ? error : "sqlite error";
    sqlite3_free(error);
    return Error{ErrorCode::kIo, message};
  }
  return Ok{};
}

Status SqliteJobStore::save(const StoredJob& stored) {
  if (!db_) return Ok{};
  const JobSnapshot& snapshot = stored.job;
  const v1::Job job = to_proto(snapshot);
  const std::string job_bytes = job.SerializeAsString();
  const std::string request_bytes = snapshot.spec ? to_proto(*snapshot.spec).SerializeAsString() : std::string();
  const std::lock_guard<std::mutex> lock(mutex_);
  Statement st(db_,
               "INSERT OR REPLACE INTO jobs (id, ord, state, finished, job, request, client, start_tag, finish_tag) "
               "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)");
  if (!st.ok()) return Error{ErrorCode::kIo, path_.string() + ": " + sqlite3_errmsg(db_)};
  sqlite3_bind_text(st.get(), 1, job.job_id().c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_int64(st.get(), 2, static_cast<sqlite3_int64>(stored.order));
  sqlite3_bind_int(st.get(), 3, static_cast<int>(job.state()));
  sqlite3_bind_double(st.get(), 4, job.finished_unix());
  sqlite3_bind_blob(st.get(), 5, job_bytes.data(), static_cast<int>(job_bytes.size()), SQLITE_TRANSIENT);
  sqlite3_bind_blob(st.get(), 6, request_bytes.data(), static_cast<int>(request_bytes.size()), SQLITE_TRANSIENT);
  sqlite3_bind_text(st.get(), 7, stored.client.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_double(st.get(), 8, stored.fair.start);
  sqlite3_bind_double(st.get(), 9, stored.fair.finish);
  if (sqlite3_step(st.get()) != SQLITE_DONE) {
    return Error{ErrorCode::kIo, path_.string() + ": cannot store job " + job.job_id() + ": " + sqlite3_errmsg(db_)};
  }
  return Ok{};
}

Result<std::vector<StoredJob>> SqliteJobStore::load_all(std::vector<std::string>* skipped) {
  std::vector<StoredJob> out;
  if (!db_) return out;
  const std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::string> bad;
  {
    Statement st(db_, "SELECT id, ord, job, request, client, start_tag, finish_tag FROM jobs ORDER BY ord");
    if (!st.ok()) return Error{ErrorCode::kIo, path_.string() + ": " + sqlite3_errmsg(db_)};
    int rc = 0;
    while ((rc = sqlite3_step(st.get())) == SQLITE_ROW) {
      const auto* id = reinterpret_cast<const char*>(sqlite3_column_text(st.get(), 0));
      const auto order = static_cast<std::uint64_t>(sqlite3_column_int64(st.get(), 1));
      const void* jb = sqlite3_column_blob(st.get(), 2);
      const int jn = sqlite3_column_bytes(st.get(), 2);
      const void* rb = sqlite3_column_blob(st.get(), 3);
      const int rn = sqlite3_column_bytes(st.get(), 3);
      v1::Job job;
      v1::SubmitJobRequest request;
      const bool parsed = job.ParseFromArray(jb, jn) && request.ParseFromArray(rb, rn) && id && job.job_id() == id;
      // Recovered jobs run with the limits of the server that accepted them.
      auto spec = parsed ? to_job_spec(request, std::numeric_limits<std::size_t>::max())
                         : Result<JobSpec>(invalid_argument("unreadable"));
      auto snapshot = spec ? from_proto(job, std::make_shared<const JobSpec>(std::move(*spec)))
                           : Result<JobSnapshot>(spec.error());
      if (!snapshot) {
        bad.emplace_back(id ? id : "?");
        continue;
      }
      const auto* client = reinterpret_cast<const char*>(sqlite3_column_text(st.get(), 4));
      out.push_back({order, std::move(*snapshot), client ? client : "",
                     {sqlite3_column_double(st.get(), 5), sqlite3_column_double(st.get(), 6)}});
    }
    if (rc != SQLITE_DONE) return Error{ErrorCode::kIo, path_.string() + ": " + sqlite3_errmsg(db_)};
  }
  for (const auto& id : bad) {
    Statement del(db_, "DELETE FROM jobs WHERE id = ?");
    sqlite3_bind_text(del.get(), 1, id.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_step(del.get());
  }
  if (skipped) *skipped = std::move(bad);
  return out;
}

Status SqliteJobStore::remove(const std::string& job_id) {
  if (!db_) return Ok{};
  const std::lock_guard<std::mutex> lock(mutex_);
  Statement del(db_, "DELETE FROM jobs WHERE id = ?");
  sqlite3_bind_text(del.get(), 1, job_id.c_str(), -1, SQLITE_TRANSIENT);
  if (sqlite3_step(del.get()) != SQLITE_DONE) {
    return Error{ErrorCode::kIo, path_.string() + ": cannot forget job " + job_id + ": " + sqlite3_errmsg(db_)};
  }
  return Ok{};
}

Result<std::size_t> SqliteJobStore::apply_retention(double max_age_seconds, std::uint64_t max_bytes) {
  if (!db_) return std::size_t{0};
  const std::lock_guard<std::mutex> lock(mutex_);
  // The orders of the jobs about to be forgotten stay used: their ids are not given out again.
  if (Status s = remember_next_order(); !s) return s.error();
  const double now = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  std::size_t dropped = 0;
  {
    Statement st(db_, "DELETE FROM jobs WHERE state IN (3, 4, 5) AND finished > 0 AND finished < ?");
    sqlite3_bind_double(st.get(), 1, now - max_age_seconds);
    if (sqlite3_step(st.get()) != SQLITE_DONE) return Error{ErrorCode::kIo, sqlite3_errmsg(db_)};
    dropped += static_cast<std::size_t>(sqlite3_changes(db_));
  }
  // Newest finished jobs are kept while their results fit in max_bytes.
  std::vector<std::string> victims;
  {
    Statement st(db_, "SELECT id, length(job) FROM jobs WHERE state IN (3, 4, 5) ORDER BY finished DESC");
    std::uint64_t total = 0;
    while (sqlite3_step(st.get()) == SQLITE_ROW) {
      total += static_cast<std::uint64_t>(sqlite3_column_int64(st.get(), 1));
      if (total > max_bytes) victims.emplace_back(reinterpret_cast<const char*>(sqlite3_column_text(st.get(), 0)));
    }
  }
  for (const auto& id : victims) {
    Statement del(db_, "DELETE FROM jobs WHERE id = ?");
    sqlite3_bind_text(del.get(), 1, id.c_str(), -1, SQLITE_TRANSIENT);
    if (sqlite3_step(del.get()) == SQLITE_DONE) ++dropped;
  }
  return dropped;
}

Result<std::string> SqliteJobStore::meta(const char* key) {
  Statement st(db_, "SELECT value FROM meta WHERE key = ?");
  if (!st.ok()) return Error{ErrorCode::kIo, path_.string() + ": " + sqlite3_errmsg(db_)};
  sqlite3_bind_text(st.get(), 1, key, -1, SQLITE_TRANSIENT);
  const int rc = sqlite3_step(st.get());
  if (rc == SQLITE_DONE) return std::string();
  if (rc != SQLITE_ROW) return Error{ErrorCode::kIo, path_.string() + ": " + sqlite3_errmsg(db_)};
  const auto* text = reinterpret_cast<const char*>(sqlite3_column_text(st.get(), 0));
  return std::string(text ? text : "");
}

Status SqliteJobStore::set_meta(const char* key, const std::string& value) {
  Statement st(db_, "INSERT OR REPLACE INTO meta (key, value) VALUES (?, ?)");
  if (!st.ok()) return Error{ErrorCode::kIo, path_.string() + ": " + sqlite3_errmsg(db_)};
  sqlite3_bind_text(st.get(), 1, key, -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st.get(), 2, value.c_str(), -1, SQLITE_TRANSIENT);
  if (sqlite3_step(st.get()) != SQLITE_DONE) {
    return Error{ErrorCode::kIo, path_.string() + ": cannot store " + key + ": " + sqlite3_errmsg(db_)};
  }
  return Ok{};
}

Result<std::string> SqliteJobStore::server_id() {
  const std::lock_guard<std::mutex> lock(mutex_);
  if (!db_) {
    if (memory_server_id_.empty()) memory_server_id_ = random_server_id();
    return memory_server_id_;
  }
  auto stored = meta("server_id");
  if (!stored) return stored.error();
  if (!stored->empty()) return *stored;
  const std::string id = random_server_id();
  if (Status s = set_meta("server_id", id); !s) return s.error();
  return id;
}

Result<std::uint64_t> SqliteJobStore::next_order() {
  if (!db_) return std::uint64_t{1};
  const std::lock_guard<std::mutex> lock(mutex_);
  return next_order_locked();
}

Status SqliteJobStore::remember_next_order() {
  auto next = next_order_locked();
  if (!next) return next.error();
  return set_meta("next_order", std::to_string(*next));
}

Result<std::uint64_t> SqliteJobStore::next_order_locked() {
  std::uint64_t next = 1;
  auto stored = meta("next_order");
  if (!stored) return stored.error();
  if (!stored->empty()) next = std::max<std::uint64_t>(next, std::strtoull(stored->c_str(), nullptr, 10));
  Statement st(db_, "SELECT MAX(ord) FROM jobs");
  if (st.ok() && sqlite3_step(st.get()) == SQLITE_ROW && sqlite3_column_type(st.get(), 0) != SQLITE_NULL) {
    next = std::max(next, static_cast<std::uint64_t>(sqlite3_column_int64(st.get(), 0)) + 1);
  }
  return next;
}

}  // namespace isocorr::jobs
