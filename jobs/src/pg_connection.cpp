#include "isocorr/jobs/pg_connection.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <regex>

namespace isocorr::jobs {

std::string redact_database_uri(std::string_view uri) {
  std::string out(uri);
  // postgresql://user:secret@host -> postgresql://user:***@host (the userinfo ends at the last '@'
  // before the path).
  if (const auto scheme = out.find("://"); scheme != std::string::npos) {
    const auto path = out.find('/', scheme + 3);
    const auto at = out.rfind('@', path == std::string::npos ? std::string::npos : path);
    if (at != std::string::npos && at > scheme) {
      const auto colon = out.find(':', scheme + 3);
      if (colon != std::string::npos && colon < at) out.replace(colon + 1, at - colon - 1, "***");
    }
  }
  // Keyword form and query parameters: password=secret.
  static const std::regex keyword("(password\\s*=\\s*)('[^']*'|[^&\\s]*)", std::regex::icase);
  return std::regex_replace(out, keyword, "$1***");
}

void PgParams::add(std::optional<std::string> value, int format) {
  if (value) {
    values_.push_back(std::make_unique<std::string>(std::move(*value)));
    pointers_.push_back(values_.back()->data());
    lengths_.push_back(static_cast<int>(values_.back()->size()));
  } else {
    values_.push_back(nullptr);
    pointers_.push_back(nullptr);
    lengths_.push_back(0);
  }
  formats_.push_back(format);
}

PgParams& PgParams::text(std::string value) {
  add(std::move(value), 0);
  return *this;
}

PgParams& PgParams::number(double value) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", value);
  add(std::string(buffer), 0);
  return *this;
}

PgParams& PgParams::integer(std::int64_t value) {
  add(std::to_string(value), 0);
  return *this;
}

PgParams& PgParams::bytes(std::string value) {
  add(std::move(value), 1);
  return *this;
}

PgParams& PgParams::null() {
  add(std::nullopt, 0);
  return *this;
}

PgResult& PgResult::operator=(PgResult&& other) noexcept {
  if (this != &other) {
    if (result_) PQclear(result_);
    result_ = other.result_;
    other.result_ = nullptr;
  }
  return *this;
}

PgResult::~PgResult() {
  if (result_) PQclear(result_);
}

std::string PgResult::text(int row, int column) const {
  return std::string(PQgetvalue(result_, row, column), static_cast<std::size_t>(PQgetlength(result_, row, column)));
}

std::int64_t PgResult::integer(int row, int column) const {
  return std::strtoll(PQgetvalue(result_, row, column), nullptr, 10);
}

double PgResult::number(int row, int column) const { return std::strtod(PQgetvalue(result_, row, column), nullptr); }

std::string PgResult::bytes(int row, int column) const {
  std::size_t length = 0;
  unsigned char* decoded =
      PQunescapeBytea(reinterpret_cast<const unsigned char*>(PQgetvalue(result_, row, column)), &length);
  if (!decoded) return {};
  std::string out(reinterpret_cast<const char*>(decoded), length);
  PQfreemem(decoded);
  return out;
}

std::int64_t PgResult::affected() const {
  const char* n = result_ ? PQcmdTuples(result_) : "";
  return *n ? std::strtoll(n, nullptr, 10) : 0;
}

PgConnection::~PgConnection() {
  if (connection_) pool_->give_back(connection_);
}

Result<PgResult> PgConnection::exec(const char* sql, const PgParams& params, const char* what) {
  PGresult* raw = PQexecParams(connection_, sql, params.size(), nullptr, params.values(), params.lengths(),
                               params.formats(), 0);
  const ExecStatusType status = raw ? PQresultStatus(raw) : PGRES_FATAL_ERROR;
  if (status == PGRES_COMMAND_OK || status == PGRES_TUPLES_OK) return PgResult(raw);
  std::string message = raw ? PQresultErrorMessage(raw) : PQerrorMessage(connection_);
  if (raw) PQclear(raw);
  while (!message.empty() && (message.back() == '\n' || message.back() == ' ')) message.pop_back();
  // A connection the server dropped (restart, network) is opened again for its next user.
  if (PQstatus(connection_) == CONNECTION_BAD) PQreset(connection_);
  return Error{ErrorCode::kIo, std::string("database: cannot ") + what + ": " + message};
}

Status PgConnection::begin() {
  auto r = exec("BEGIN", {}, "begin a transaction");
  if (!r) return r.error();
  return Ok{};
}

Status PgConnection::commit() {
  auto r = exec("COMMIT", {}, "commit");
  if (!r) return r.error();
  return Ok{};
}

void PgConnection::rollback() { (void)exec("ROLLBACK", {}, "roll back"); }

Result<std::unique_ptr<PgPool>> PgPool::open(const std::string& uri, std::size_t size) {
  std::unique_ptr<PgPool> pool(new PgPool());
  pool->uri_ = uri;
  pool->redacted_ = redact_database_uri(uri);
  for (std::size_t i = 0; i < std::max<std::size_t>(size, 1); ++i) {
    std::string error;
    PGconn* c = pool->connect_extra(&error);
    if (!c) return Error{ErrorCode::kUnavailable, "cannot connect to the database " + pool->redacted_ + ": " + error};
    pool->all_.push_back(c);
    pool->free_.push_back(c);
  }
  return pool;
}

PGconn* PgPool::connect_extra(std::string* error) const {
  PGconn* c = PQconnectdb(uri_.c_str());
  if (!c || PQstatus(c) != CONNECTION_OK) {
    if (error) *error = c ? redact_database_uri(PQerrorMessage(c)) : "out of memory";
    while (error && !error->empty() && (error->back() == '\n' || error->back() == ' ')) error->pop_back();
    if (c) PQfinish(c);
    return nullptr;
  }
  // Notices (e.g. "relation already exists, skipping") are not the daemon's business.
  PQsetNoticeProcessor(c, [](void*, const char*) {}, nullptr);
  return c;
}

PgPool::~PgPool() {
  for (PGconn* c : all_) PQfinish(c);
}

PgConnection PgPool::take() {
  std::unique_lock<std::mutex> lock(mutex_);
  returned_.wait(lock, [&] { return !free_.empty(); });
  PGconn* c = free_.back();
  free_.pop_back();
  return PgConnection(*this, c);
}

void PgPool::give_back(PGconn* c) {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    free_.push_back(c);
  }
  returned_.notify_one();
}

}  // namespace isocorr::jobs
