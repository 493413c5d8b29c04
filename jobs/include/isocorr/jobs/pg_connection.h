// libpq, as the PostgreSQL job store uses it: a pool of connections to one database, statements
// with parameters only (PQexecParams: values never spliced into SQL text), results that free
// themselves, and URIs with the password blanked for logs.
#pragma once

#include <libpq-fe.h>

#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "isocorr/util/status.h"

namespace isocorr::jobs {

// `uri` with the password (postgresql://user:PASSWORD@host/...) and any password=... keyword
// replaced by "***", for logs and error messages. O(size).
std::string redact_database_uri(std::string_view uri);

// The parameters of one statement: text values (numbers as decimal text), bytea values sent
// binary, or NULL. $1 is the first added.
class PgParams {
 public:
  PgParams& text(std::string value);
  PgParams& number(double value);  // 17 significant digits: a double round-trips
  PgParams& integer(std::int64_t value);
  PgParams& bytes(std::string value);  // for a bytea parameter
  PgParams& null();
  int size() const { return static_cast<int>(values_.size()); }
  const char* const* values() const { return pointers_.data(); }
  const int* lengths() const { return lengths_.data(); }
  const int* formats() const { return formats_.data(); }

 private:
  void add(std::optional<std::string> value, int format);
  std::vector<std::unique_ptr<std::string>> values_;  // stable addresses
  std::vector<const char*> pointers_;
  std::vector<int> lengths_, formats_;
};

// A statement's result (text format), freed with it.
class PgResult {
 public:
  explicit PgResult(PGresult* result = nullptr) : result_(result) {}
  PgResult(PgResult&& other) noexcept : result_(other.result_) { other.result_ = nullptr; }
  PgResult& operator=(PgResult&& other) noexcept;
  ~PgResult();
  int rows() const { return result_ ? PQntuples(result_) : 0; }
  bool null(int row, int column) const { return PQgetisnull(result_, row, column) != 0; }
  std::string text(int row, int column) const;
  std::int64_t integer(int row, int column) const;
  double number(int row, int column) const;
  std::string bytes(int row, int column) const;  // a bytea column, decoded
  std::int64_t affected() const;                  // rows an INSERT/UPDATE/DELETE touched

 private:
  PGresult* result_ = nullptr;
};

class PgPool;

// One connection taken from the pool for a while (returned when this goes).
class PgConnection {
 public:
  PgConnection(PgPool& pool, PGconn* connection) : pool_(&pool), connection_(connection) {}
  PgConnection(PgConnection&& other) noexcept : pool_(other.pool_), connection_(other.connection_) {
    other.connection_ = nullptr;
  }
  PgConnection& operator=(PgConnection&&) = delete;
  ~PgConnection();
  // Runs `sql` with `params` ($1, $2, ...). kIo naming `what` and the server's message (never
  // the URI) when it fails; a broken connection is reset for its next user.
  Result<PgResult> exec(const char* sql, const PgParams& params = {}, const char* what = "query");
  // A transaction: begin(), statements, then commit(); on any failure rollback() (harmless
  // when none is open).
  Status begin();
  Status commit();
  void rollback();
  PGconn* raw() { return connection_; }

 private:
  PgPool* pool_;
  PGconn* connection_;
};

class PgPool {
 public:
  // `size` connections to `uri`, opened now. kUnavailable naming the host (password blanked)
  // and libpq's reason when the first one cannot connect. O(size) round trips.
  static Result<std::unique_ptr<PgPool>> open(const std::string& uri, std::size_t size);
  ~PgPool();
  PgPool(const PgPool&) = delete;
  PgPool& operator=(const PgPool&) = delete;
  // A free connection, waiting while all are taken. Thread-safe.
  PgConnection take();
  // A connection of its own, outside the pool (the listener's). Null when it cannot connect.
  PGconn* connect_extra(std::string* error) const;
  const std::string& redacted_uri() const { return redacted_; }

 private:
  friend class PgConnection;
  PgPool() = default;
  void give_back(PGconn* connection);
  std::string uri_, redacted_;
  std::mutex mutex_;
  std::condition_variable returned_;
  std::vector<PGconn*> free_;
  std::vector<PGconn*> all_;
};

}  // namespace isocorr::jobs
