#include "isocorr/jobs/postgres_job_store.h"

#include <sys/select.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "isocorr/jobs/event_log.h"
#include "isocorr/jobs/job_conversion.h"

namespace isocorr::jobs {
namespace {

// v1::JobState numbers, as the state column holds them.
constexpr int kQueued = 1, kRunning = 2;
constexpr const char* kJobsChannel = "isocorr_jobs";
constexpr const char* kEventsChannel = "isocorr_events";

// The schema, one entry per version; a version is applied once, in order, in one transaction.
const char* const kMigrations[] = {
    // 1: jobs with their fair tags and leases, their events, the fair clock, meshes and owners.
    "CREATE TABLE meta (key text PRIMARY KEY, value text NOT NULL);"
    "CREATE SEQUENCE job_order START 1;"
    "CREATE TABLE jobs ("
    "  id text PRIMARY KEY, ord bigint NOT NULL, state smallint NOT NULL, priority bigint NOT NULL,"
    "  client text NOT NULL, start_tag double precision NOT NULL, finish_tag double precision NOT NULL,"
    "  owner text NOT NULL, submitted double precision NOT NULL, started double precision NOT NULL DEFAULT 0,"
    "  finished double precision NOT NULL DEFAULT 0, lease_owner text, lease_expires timestamptz,"
    "  attempts integer NOT NULL DEFAULT 0, cancel_requested boolean NOT NULL DEFAULT false,"
    "  job bytea NOT NULL, request bytea NOT NULL);"
    "CREATE INDEX jobs_queue ON jobs (priority DESC, start_tag, ord) WHERE state = 1;"
    "CREATE INDEX jobs_active_client ON jobs (client, priority) WHERE state IN (1, 2);"
    "CREATE INDEX jobs_leases ON jobs (lease_expires) WHERE state = 2;"
    "CREATE INDEX jobs_owner_ord ON jobs (owner, ord);"
    "CREATE TABLE fair_clock (priority bigint PRIMARY KEY, virtual_time double precision NOT NULL);"
    "CREATE TABLE job_events (id bigserial PRIMARY KEY,"
    "  job_id text NOT NULL REFERENCES jobs (id) ON DELETE CASCADE, event bytea NOT NULL);"
    "CREATE INDEX job_events_job ON job_events (job_id, id);"
    "CREATE TABLE meshes (id text PRIMARY KEY, format smallint NOT NULL, size_bytes bigint NOT NULL,"
    "  vertices bigint NOT NULL, faces bigint NOT NULL, bytes bytea NOT NULL);"
    "CREATE TABLE mesh_owners (mesh_id text NOT NULL REFERENCES meshes (id) ON DELETE CASCADE,"
    "  owner text NOT NULL, PRIMARY KEY (mesh_id, owner));",
};

// Any daemon's key for the migration lock ("isocorr" in ASCII).
constexpr std::int64_t kMigrationLock = 0x69736f636f7272;
// The key that serialises admissions (fair tags and limits are computed from the table).
constexpr std::int64_t kAdmissionLock = 0x69736f636f7273;

// The columns every job read selects, in this order (parse_job reads them).
constexpr const char* kJobColumns = "id, ord, state, client, start_tag, finish_tag, started, finished, job, request";

// A job row as the job layer sees it: its bytes, with the state and times of the queue columns
// (the bytes are rewritten only when the job ends).
Result<StoredJob> parse_job(const PgResult& r, int row) {
  v1::Job job;
  v1::SubmitJobRequest request;
  const std::string job_bytes = r.bytes(row, 8), request_bytes = r.bytes(row, 9);
  if (!job.ParseFromString(job_bytes) || !request.ParseFromString(request_bytes)) {
    return invalid_argument("job " + r.text(row, 0) + ": unreadable row");
  }
  auto spec = to_job_spec(request, std::numeric_limits<std::size_t>::max());
  if (!spec) return Error{spec.error().code, "job " + r.text(row, 0) + ": " + spec.error().message};
  const auto state = static_cast<v1::JobState>(r.integer(row, 2));
  if (!is_finished(from_proto(state))) {
    job.set_state(state);
    job.set_started_unix(r.number(row, 6));
  }
  auto snapshot = from_proto(job, std::make_shared<const JobSpec>(std::move(*spec)));
  if (!snapshot) return snapshot.error();
  StoredJob out;
  out.order = static_cast<std::uint64_t>(r.integer(row, 1));
  out.job = std::move(*snapshot);
  out.client = r.text(row, 3);
  out.fair = {r.number(row, 4), r.number(row, 5)};
  return out;
}

std::string job_bytes(const JobSnapshot& job) { return to_proto(job).SerializeAsString(); }

// A text[] literal for a parameter ({"a","b"}); ids are the daemon's own (letters, digits, '-').
std::string text_array(const std::vector<std::string>& items) {
  std::string out = "{";
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (i) out += ',';
    out += '"';
    for (const char c : items[i]) {
      if (c == '"' || c == '\\') out += '\\';
      out += c;
    }
    out += '"';
  }
  return out + "}";
}

// The job's final event, stored and announced to its watchers inside the caller's transaction
// (the notification goes out when it commits). kIo when the event cannot be stored.
Status store_final_event(PgConnection& c, const JobSnapshot& job) {
  const JobEvent e{0, unix_now(), FinishedEvent{job}};
  auto r = c.exec("INSERT INTO job_events (job_id, event) VALUES ($1, $2)",
                  PgParams().text(job.id).bytes(to_proto(e, job.id).SerializeAsString()), "store the final event");
  if (!r) return r.error();
  (void)c.exec("SELECT pg_notify($1, $2)", PgParams().text(kEventsChannel).text(job.id), "notify");
  return Ok{};
}

}  // namespace

int PostgresJobStore::schema_version() { return static_cast<int>(std::size(kMigrations)); }

Result<std::unique_ptr<PostgresJobStore>> PostgresJobStore::open(const std::string& uri, PostgresStoreOptions options) {
  auto pool = PgPool::open(uri, options.connections);
  if (!pool) return pool.error();
  std::unique_ptr<PostgresJobStore> store(new PostgresJobStore(std::move(*pool)));
  if (Status s = store->migrate(); !s) return s.error();
  return store;
}

PostgresJobStore::~PostgresJobStore() { stop_notifications(); }

Status PostgresJobStore::migrate() {
  auto c = pool_->take();
  if (Status s = c.begin(); !s) return s;
  const auto fail = [&](const Error& e) -> Status {
    c.rollback();
    return Error{ErrorCode::kIo, "database " + pool_->redacted_uri() + ": " + e.message};
  };
  // Daemons starting together: one migrates, the others wait here and then find it done.
  if (auto r = c.exec("SELECT pg_advisory_xact_lock($1)", PgParams().integer(kMigrationLock), "lock the schema"); !r) {
    return fail(r.error());
  }
  if (auto r = c.exec("CREATE TABLE IF NOT EXISTS isocorr_schema (version integer PRIMARY KEY, "
                      "applied_at timestamptz NOT NULL DEFAULT now())",
                      {}, "create the schema table");
      !r) {
    return fail(r.error());
  }
  auto current = c.exec("SELECT COALESCE(MAX(version), 0) FROM isocorr_schema", {}, "read the schema version");
  if (!current) return fail(current.error());
  const int have = static_cast<int>(current->integer(0, 0));
  if (have > schema_version()) {
    c.rollback();
    return Error{ErrorCode::kIo, "database " + pool_->redacted_uri() + ": its schema is version " +
                                     std::to_string(have) + ", newer than this daemon's " +
                                     std::to_string(schema_version()) + "; upgrade the daemon"};
  }
  for (int v = have + 1; v <= schema_version(); ++v) {
    // A migration is several statements: PQexec's simple protocol runs them (no parameters).
    PGresult* raw = PQexec(c.raw(), kMigrations[v - 1]);
    const bool ok = raw && PQresultStatus(raw) == PGRES_COMMAND_OK;
    const std::string message = raw ? PQresultErrorMessage(raw) : "no result";
    if (raw) PQclear(raw);
    if (!ok) return fail(Error{ErrorCode::kIo, "migration to version " + std::to_string(v) + ": " + message});
    if (auto r = c.exec("INSERT INTO isocorr_schema (version) VALUES ($1)", PgParams().integer(v), "record the migration");
        !r) {
      return fail(r.error());
    }
  }
  if (Status s = c.commit(); !s) return fail(s.error());
  return Ok{};
}

Status PostgresJobStore::drop_everything_for_tests() {
  auto c = pool_->take();
  PGresult* raw = PQexec(c.raw(),
                         "DROP TABLE IF EXISTS mesh_owners, meshes, job_events, fair_clock, jobs, meta, isocorr_schema "
                         "CASCADE; DROP SEQUENCE IF EXISTS job_order");
  const bool ok = raw && PQresultStatus(raw) == PGRES_COMMAND_OK;
  if (raw) PQclear(raw);
  if (!ok) return Error{ErrorCode::kIo, "cannot drop the schema"};
  return migrate();
}

Status PostgresJobStore::save(const StoredJob& stored) {
  const JobSnapshot& job = stored.job;
  auto c = pool_->take();
  PgParams p;
  p.text(job.id)
      .integer(static_cast<std::int64_t>(stored.order))
      .integer(static_cast<int>(to_proto(job.state)))
      .integer(job.spec ? job.spec->priority : 0)
      .text(stored.client)
      .number(stored.fair.start)
      .number(stored.fair.finish)
      .text(job.owner)
      .number(job.submitted_unix)
      .number(job.started_unix)
      .number(job.finished_unix)
      .bytes(job_bytes(job))
      .bytes(job.spec ? to_proto(*job.spec).SerializeAsString() : std::string());
  auto r = c.exec(
      "INSERT INTO jobs (id, ord, state, priority, client, start_tag, finish_tag, owner, submitted, started, finished, "
      "job, request) VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13) "
      "ON CONFLICT (id) DO UPDATE SET state = EXCLUDED.state, started = EXCLUDED.started, "
      "finished = EXCLUDED.finished, job = EXCLUDED.job",
      p, "store a job");
  if (!r) return r.error();
  return Ok{};
}

Status PostgresJobStore::remove(const std::string& job_id) {
  auto c = pool_->take();
  auto r = c.exec("DELETE FROM jobs WHERE id = $1", PgParams().text(job_id), "forget a job");
  if (!r) return r.error();
  return Ok{};
}

Result<std::vector<StoredJob>> PostgresJobStore::load_all(std::vector<std::string>* skipped) {
  auto c = pool_->take();
  auto r = c.exec((std::string("SELECT ") + kJobColumns + " FROM jobs ORDER BY ord").c_str(), {}, "read the jobs");
  if (!r) return r.error();
  std::vector<StoredJob> out;
  for (int i = 0; i < r->rows(); ++i) {
    auto job = parse_job(*r, i);
    if (job) {
      out.push_back(std::move(*job));
    } else if (skipped) {
      skipped->push_back(r->text(i, 0));
    }
  }
  return out;
}

Result<std::size_t> PostgresJobStore::apply_retention(double max_age_seconds, std::uint64_t max_bytes) {
  auto c = pool_->take();
  auto old = c.exec("DELETE FROM jobs WHERE state IN (3, 4, 5) AND finished > 0 AND finished < $1",
                    PgParams().number(unix_now() - max_age_seconds), "apply retention");
  if (!old) return old.error();
  // Newest finished jobs are kept while their results fit in max_bytes.
  auto big = c.exec(
      "DELETE FROM jobs WHERE id IN (SELECT id FROM (SELECT id, SUM(length(job)) OVER (ORDER BY finished DESC, id) AS "
      "total FROM jobs WHERE state IN (3, 4, 5)) t WHERE total > $1)",
      PgParams().integer(static_cast<std::int64_t>(std::min<std::uint64_t>(max_bytes, 1ull << 62))),
      "apply retention by size");
  if (!big) return big.error();
  return static_cast<std::size_t>(old->affected() + big->affected());
}

Result<std::string> PostgresJobStore::server_id() {
  auto c = pool_->take();
  // The first daemon's draw wins; every other reads it back.
  auto r = c.exec(
      "WITH drawn AS (INSERT INTO meta (key, value) VALUES ('server_id', $1) ON CONFLICT (key) DO NOTHING "
      "RETURNING value) SELECT value FROM drawn UNION ALL SELECT value FROM meta WHERE key = 'server_id' LIMIT 1",
      PgParams().text(random_server_id()), "read the server id");
  if (!r) return r.error();
  if (r->rows() == 0) return Error{ErrorCode::kIo, "database: no server id"};
  return r->text(0, 0);
}

Result<std::uint64_t> PostgresJobStore::next_order() {
  auto c = pool_->take();
  auto r = c.exec("SELECT last_value + CASE WHEN is_called THEN 1 ELSE 0 END FROM job_order", {}, "read the job order");
  if (!r) return r.error();
  return static_cast<std::uint64_t>(r->integer(0, 0));
}

Result<std::uint64_t> PostgresJobStore::allocate_order() {
  auto c = pool_->take();
  auto r = c.exec("SELECT nextval('job_order')", {}, "draw a job order");
  if (!r) return r.error();
  return static_cast<std::uint64_t>(r->integer(0, 0));
}

Result<Enqueued> PostgresJobStore::enqueue(StoredJob& stored, double weight, std::size_t queue_size,
                                           std::size_t max_per_client) {
  if (!(weight > 0) || !std::isfinite(weight)) weight = kDefaultShareWeight;
  JobSnapshot& job = stored.job;
  const std::int64_t priority = job.spec->priority;
  auto c = pool_->take();
  const auto fail = [&](Error e) -> Result<Enqueued> {
    c.rollback();
    return e;
  };
  if (Status s = c.begin(); !s) return s.error();
  if (auto r = c.exec("SELECT pg_advisory_xact_lock($1)", PgParams().integer(kAdmissionLock), "lock the queue"); !r) {
    return fail(r.error());
  }
  auto room = c.exec("SELECT COUNT(*) FILTER (WHERE state = 1), COUNT(*) FILTER (WHERE client = $1) FROM jobs "
                     "WHERE state IN (1, 2)",
                     PgParams().text(stored.client), "count the queue");
  if (!room) return fail(room.error());
  if (static_cast<std::size_t>(room->integer(0, 0)) >= queue_size) {
    return fail({ErrorCode::kResourceExhausted,
                 "the queue is full (" + std::to_string(queue_size) + " jobs waiting); try again later"});
  }
  if (static_cast<std::size_t>(room->integer(0, 1)) >= max_per_client) {
    return fail({ErrorCode::kResourceExhausted,
                 "this client already has " + std::to_string(max_per_client) +
                     " jobs queued or running (the server's per-client limit); wait for one to finish"});
  }
  // fair_share.h's rule: S = max(V, the client's largest active finish tag), F = S + 1/weight.
  auto tags = c.exec(
      "SELECT GREATEST(COALESCE((SELECT virtual_time FROM fair_clock WHERE priority = $1), 0), "
      "COALESCE((SELECT MAX(finish_tag) FROM jobs WHERE client = $2 AND priority = $1 AND state IN (1, 2)), 0))",
      PgParams().integer(priority).text(stored.client), "compute the fair share");
  if (!tags) return fail(tags.error());
  stored.fair = next_fair_tag(tags->number(0, 0), 0, weight);
  PgParams p;
  p.text(job.id)
      .integer(static_cast<std::int64_t>(stored.order))
      .integer(kQueued)
      .integer(priority)
      .text(stored.client)
      .number(stored.fair.start)
      .number(stored.fair.finish)
      .text(job.owner)
      .number(job.submitted_unix)
      .bytes(job_bytes(job))
      .bytes(to_proto(*job.spec).SerializeAsString());
  if (auto r = c.exec("INSERT INTO jobs (id, ord, state, priority, client, start_tag, finish_tag, owner, submitted, job, "
                      "request) VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11)",
                      p, "queue a job");
      !r) {
    return fail(r.error());
  }
  auto position = c.exec(
      "SELECT COUNT(*) FROM jobs WHERE state = 1 AND (priority > $1 OR (priority = $1 AND (start_tag < $2 OR "
      "(start_tag = $2 AND ord < $3))))",
      PgParams().integer(priority).number(stored.fair.start).integer(static_cast<std::int64_t>(stored.order)),
      "find the queue position");
  if (!position) return fail(position.error());
  Enqueued out;
  out.position = static_cast<std::uint32_t>(position->integer(0, 0));
  const JobEvent queued{0, unix_now(), QueuedEvent{out.position}};
  auto event = c.exec("INSERT INTO job_events (job_id, event) VALUES ($1, $2) RETURNING id",
                      PgParams().text(job.id).bytes(to_proto(queued, job.id).SerializeAsString()), "store an event");
  if (!event) return fail(event.error());
  out.event_cursor = static_cast<std::uint64_t>(event->integer(0, 0));
  if (auto r = c.exec("SELECT pg_notify($1, $2)", PgParams().text(kJobsChannel).text(job.id), "notify"); !r) {
    return fail(r.error());
  }
  if (Status s = c.commit(); !s) return fail(s.error());
  return out;
}

Result<std::optional<StoredJob>> PostgresJobStore::claim(const std::string& worker, double lease_seconds) {
  auto c = pool_->take();
  const auto fail = [&](Error e) -> Result<std::optional<StoredJob>> {
    c.rollback();
    return e;
  };
  if (Status s = c.begin(); !s) return s.error();
  // A dead daemon's jobs: their leases lapsed; back to the queue in their old places.
  if (auto r = c.exec("UPDATE jobs SET state = 1, lease_owner = NULL, lease_expires = NULL, started = 0 "
                      "WHERE state = 2 AND lease_expires < now()",
                      {}, "take back lapsed leases");
      !r) {
    return fail(r.error());
  }
  auto r = c.exec((std::string("UPDATE jobs SET state = 2, lease_owner = $1, lease_expires = now() + $2 * interval "
                               "'1 second', attempts = attempts + 1, started = extract(epoch FROM clock_timestamp()) "
                               "WHERE id = (SELECT id FROM jobs WHERE state = 1 ORDER BY priority DESC, start_tag, ord "
                               "LIMIT 1 FOR UPDATE SKIP LOCKED) RETURNING ") +
                       kJobColumns + ", priority")
                      .c_str(),
                  PgParams().text(worker).number(lease_seconds), "claim a job");
  if (!r) return fail(r.error());
  if (r->rows() == 0) {
    if (Status s = c.commit(); !s) return s.error();
    return std::optional<StoredJob>();
  }
  auto job = parse_job(*r, 0);
  // The priority's virtual time reaches the start tag of the job that starts.
  if (auto v = c.exec("INSERT INTO fair_clock (priority, virtual_time) VALUES ($1, $2) ON CONFLICT (priority) DO "
                      "UPDATE SET virtual_time = GREATEST(fair_clock.virtual_time, EXCLUDED.virtual_time)",
                      PgParams().integer(r->integer(0, 10)).number(r->number(0, 4)), "advance the fair clock");
      !v) {
    return fail(v.error());
  }
  if (!job) {
    // An unreadable row must not be claimed over and over: it fails for good.
    (void)c.exec("UPDATE jobs SET state = 4, finished = extract(epoch FROM now()), lease_owner = NULL WHERE id = $1",
                 PgParams().text(r->text(0, 0)), "fail an unreadable job");
    if (Status s = c.commit(); !s) return s.error();
    return std::optional<StoredJob>();
  }
  if (Status s = c.commit(); !s) return s.error();
  return std::optional<StoredJob>(std::move(*job));
}

Result<LeaseCheck> PostgresJobStore::renew(const std::string& worker, const std::vector<std::string>& job_ids,
                                           double lease_seconds) {
  LeaseCheck out;
  if (job_ids.empty()) return out;
  auto c = pool_->take();
  auto r = c.exec("UPDATE jobs SET lease_expires = now() + $2 * interval '1 second' WHERE id = ANY($3::text[]) AND "
                  "lease_owner = $1 AND state = 2 RETURNING id, cancel_requested",
                  PgParams().text(worker).number(lease_seconds).text(text_array(job_ids)), "renew leases");
  if (!r) return r.error();
  std::vector<std::string> held;
  for (int i = 0; i < r->rows(); ++i) {
    held.push_back(r->text(i, 0));
    if (r->text(i, 1) == "t") out.cancel_requested.push_back(r->text(i, 0));
  }
  for (const auto& id : job_ids) {
    if (std::find(held.begin(), held.end(), id) == held.end()) out.lost.push_back(id);
  }
  return out;
}

Result<bool> PostgresJobStore::finish(const std::string& worker, const StoredJob& stored) {
  const JobSnapshot& job = stored.job;
  auto c = pool_->take();
  const auto fail = [&](Error e) -> Result<bool> {
    c.rollback();
    return e;
  };
  if (Status s = c.begin(); !s) return s.error();
  auto r = c.exec("UPDATE jobs SET state = $3, started = $4, finished = $5, job = $6, lease_owner = NULL, "
                  "lease_expires = NULL WHERE id = $1 AND lease_owner = $2 AND state = 2",
                  PgParams()
                      .text(job.id)
                      .text(worker)
                      .integer(static_cast<int>(to_proto(job.state)))
                      .number(job.started_unix)
                      .number(job.finished_unix)
                      .bytes(job_bytes(job)),
                  "record a job's end");
  if (!r) return fail(r.error());
  if (r->affected() == 0) {
    c.rollback();
    return false;  // not ours any more: whoever holds it records the end
  }
  if (Status e = store_final_event(c, job); !e) return fail(e.error());
  (void)c.exec("SELECT pg_notify($1, '')", PgParams().text(kJobsChannel), "notify");  // a worker is free
  if (Status s = c.commit(); !s) return fail(s.error());
  return true;
}

Result<bool> PostgresJobStore::finish_queued(const StoredJob& stored) {
  const JobSnapshot& job = stored.job;
  auto c = pool_->take();
  const auto fail = [&](Error e) -> Result<bool> {
    c.rollback();
    return e;
  };
  if (Status s = c.begin(); !s) return s.error();
  auto r = c.exec("UPDATE jobs SET state = $2, finished = $3, job = $4 WHERE id = $1 AND state = 1",
                  PgParams()
                      .text(job.id)
                      .integer(static_cast<int>(to_proto(job.state)))
                      .number(job.finished_unix)
                      .bytes(job_bytes(job)),
                  "cancel a queued job");
  if (!r) return fail(r.error());
  if (r->affected() == 0) {
    c.rollback();
    return false;
  }
  if (Status e = store_final_event(c, job); !e) return fail(e.error());
  if (Status s = c.commit(); !s) return fail(s.error());
  return true;
}

Status PostgresJobStore::release(const std::string& worker, const std::string& job_id) {
  auto c = pool_->take();
  auto r = c.exec("UPDATE jobs SET state = 1, lease_owner = NULL, lease_expires = NULL, started = 0 WHERE id = $1 AND "
                  "lease_owner = $2 AND state = 2",
                  PgParams().text(job_id).text(worker), "give a job back to the queue");
  if (!r) return r.error();
  (void)c.exec("SELECT pg_notify($1, $2)", PgParams().text(kJobsChannel).text(job_id), "notify");
  return Ok{};
}

Result<bool> PostgresJobStore::request_cancel(const std::string& job_id) {
  auto c = pool_->take();
  auto r = c.exec("UPDATE jobs SET cancel_requested = true WHERE id = $1 AND state = 2", PgParams().text(job_id),
                  "ask for a cancel");
  if (!r) return r.error();
  return r->affected() > 0;
}

Result<std::optional<StoredJob>> PostgresJobStore::load(const std::string& job_id) {
  auto c = pool_->take();
  auto r = c.exec((std::string("SELECT ") + kJobColumns + " FROM jobs WHERE id = $1").c_str(), PgParams().text(job_id),
                  "read a job");
  if (!r) return r.error();
  if (r->rows() == 0) return std::optional<StoredJob>();
  auto job = parse_job(*r, 0);
  if (!job) return job.error();
  return std::optional<StoredJob>(std::move(*job));
}

Result<std::vector<JobSnapshot>> PostgresJobStore::list(std::size_t limit, const std::string& owner) {
  auto c = pool_->take();
  auto r = c.exec((std::string("SELECT ") + kJobColumns +
                   " FROM jobs WHERE ($1 = '' OR owner = $1) ORDER BY ord DESC LIMIT $2")
                      .c_str(),
                  PgParams().text(owner).integer(limit == 0 ? std::numeric_limits<std::int64_t>::max()
                                                             : static_cast<std::int64_t>(limit)),
                  "list jobs");
  if (!r) return r.error();
  std::vector<JobSnapshot> out;
  for (int i = 0; i < r->rows(); ++i) {
    auto job = parse_job(*r, i);
    if (!job) continue;
    job->job.result.reset();
    out.push_back(std::move(job->job));
  }
  return out;
}

Result<std::uint32_t> PostgresJobStore::queue_position(const std::string& job_id) {
  auto c = pool_->take();
  auto r = c.exec(
      "SELECT COUNT(*) FROM jobs o, jobs j WHERE j.id = $1 AND j.state = 1 AND o.state = 1 AND (o.priority > "
      "j.priority OR (o.priority = j.priority AND (o.start_tag < j.start_tag OR (o.start_tag = j.start_tag AND o.ord < "
      "j.ord))))",
      PgParams().text(job_id), "find the queue position");
  if (!r) return r.error();
  return static_cast<std::uint32_t>(r->integer(0, 0));
}

Result<SharedQueueCounts> PostgresJobStore::counts() {
  auto c = pool_->take();
  auto r = c.exec("SELECT priority, client, COUNT(*), MIN(submitted) FROM jobs WHERE state = 1 GROUP BY priority, client",
                  {}, "count the queue");
  if (!r) return r.error();
  SharedQueueCounts out;
  const double now = unix_now();
  for (int i = 0; i < r->rows(); ++i) {
    const auto n = static_cast<std::size_t>(r->integer(i, 2));
    out.queued_by_priority[r->integer(i, 0)] += n;
    out.queued_by_client[r->text(i, 1)] += n;
    out.queued += n;
    out.oldest_queued_seconds = std::max(out.oldest_queued_seconds, now - r->number(i, 3));
  }
  return out;
}

Result<std::uint64_t> PostgresJobStore::append_events(const std::string& job_id, const std::vector<JobEvent>& events) {
  if (events.empty()) return std::uint64_t{0};
  // One statement, so one round trip and its own transaction: the batch's rows and the
  // notification commit together. A running job flushes every 50 ms (~19 times a SCAPE-sized
  // job), and as four calls (BEGIN, INSERT, pg_notify, COMMIT) the flushes were three in four of
  // the statements a job cost: isocorr_bench_service --database, 102 statements a job before,
  // 47 after. The events' bytes as a bytea[] of binary parameters would need the array wire
  // format, so they go as one parameter each.
  std::string sql = "WITH stored AS (INSERT INTO job_events (job_id, event) VALUES ";
  PgParams p;
  p.text(job_id);
  p.text(kEventsChannel);
  for (std::size_t i = 0; i < events.size(); ++i) {
    sql += (i ? ", ($1, $" : "($1, $") + std::to_string(i + 3) + ")";
    p.bytes(to_proto(events[i], job_id).SerializeAsString());
  }
  sql += " RETURNING id) SELECT (SELECT MAX(id) FROM stored), pg_notify($2, $1)";
  auto c = pool_->take();
  auto r = c.exec(sql.c_str(), p, "store events");
  if (!r) return r.error();
  return static_cast<std::uint64_t>(r->integer(0, 0));
}

Result<std::vector<std::pair<std::uint64_t, JobEvent>>> PostgresJobStore::events_after(
    const std::string& job_id, std::uint64_t cursor, std::shared_ptr<const JobSpec> spec) {
  auto c = pool_->take();
  auto r = c.exec("SELECT id, event FROM job_events WHERE job_id = $1 AND id > $2 ORDER BY id",
                  PgParams().text(job_id).integer(static_cast<std::int64_t>(cursor)), "read events");
  if (!r) return r.error();
  std::vector<std::pair<std::uint64_t, JobEvent>> out;
  for (int i = 0; i < r->rows(); ++i) {
    v1::JobEvent e;
    if (!e.ParseFromString(r->bytes(i, 1))) continue;
    auto event = from_proto(e, spec);
    if (!event) continue;
    out.emplace_back(static_cast<std::uint64_t>(r->integer(i, 0)), std::move(*event));
  }
  return out;
}

void PostgresJobStore::start_notifications(std::function<void()> on_jobs,
                                           std::function<void(const std::string&)> on_events) {
  if (listening_.exchange(true)) return;
  listener_ = std::thread([this, on_jobs = std::move(on_jobs), on_events = std::move(on_events)] {
    listen_loop(on_jobs, on_events);
  });
}

void PostgresJobStore::stop_notifications() {
  if (!listening_.exchange(false)) return;
  if (listener_.joinable()) listener_.join();
}

void PostgresJobStore::listen_loop(std::function<void()> on_jobs, std::function<void(const std::string&)> on_events) {
  PGconn* c = nullptr;
  while (listening_) {
    if (!c || PQstatus(c) != CONNECTION_OK) {
      if (c) PQfinish(c);
      c = pool_->connect_extra(nullptr);
      PGresult* r = c ? PQexec(c, "LISTEN isocorr_jobs; LISTEN isocorr_events") : nullptr;
      if (r) PQclear(r);
      if (!c) {
        std::this_thread::sleep_for(std::chrono::milliseconds(500));
        continue;
      }
      on_jobs();  // notifications may have been missed meanwhile
    }
    // Wait for the socket at most 100 ms, so that stop_notifications() is quick.
    const int socket = PQsocket(c);
    fd_set readable;
    FD_ZERO(&readable);
    FD_SET(socket, &readable);
    timeval timeout{0, 100'000};
    if (select(socket + 1, &readable, nullptr, nullptr, &timeout) <= 0) continue;
    if (!PQconsumeInput(c)) continue;  // the connection broke: reconnect above
    while (PGnotify* n = PQnotifies(c)) {
      const std::string channel = n->relname, payload = n->extra ? n->extra : "";
      PQfreemem(n);
      if (channel == kJobsChannel) {
        on_jobs();
      } else if (channel == kEventsChannel) {
        on_events(payload);
      }
    }
  }
  if (c) PQfinish(c);
}

Status PostgresJobStore::put_mesh(const StoredMesh& m, std::string_view bytes, const std::string& owner) {
  auto c = pool_->take();
  if (auto r = c.exec("INSERT INTO meshes (id, format, size_bytes, vertices, faces, bytes) VALUES ($1, $2, $3, $4, $5, "
                      "$6) ON CONFLICT (id) DO NOTHING",
                      PgParams()
                          .text(m.id)
                          .integer(static_cast<int>(m.format))
                          .integer(static_cast<std::int64_t>(m.size_bytes))
                          .integer(static_cast<std::int64_t>(m.vertices))
                          .integer(static_cast<std::int64_t>(m.faces))
                          .bytes(std::string(bytes)),
                      "store a mesh");
      !r) {
    return r.error();
  }
  return add_mesh_owner(m.id, owner);
}

Status PostgresJobStore::add_mesh_owner(const std::string& id, const std::string& owner) {
  auto c = pool_->take();
  auto r = c.exec("INSERT INTO mesh_owners (mesh_id, owner) VALUES ($1, $2) ON CONFLICT DO NOTHING",
                  PgParams().text(id).text(owner), "store a mesh's owner");
  if (!r) return r.error();
  return Ok{};
}

Result<std::optional<StoredMesh>> PostgresJobStore::find_mesh(const std::string& id) {
  auto c = pool_->take();
  auto r = c.exec("SELECT format, size_bytes, vertices, faces FROM meshes WHERE id = $1", PgParams().text(id),
                  "find a mesh");
  if (!r) return r.error();
  if (r->rows() == 0) return std::optional<StoredMesh>();
  StoredMesh m;
  m.id = id;
  m.format = static_cast<MeshFormat>(r->integer(0, 0));
  m.size_bytes = static_cast<std::size_t>(r->integer(0, 1));
  m.vertices = static_cast<std::size_t>(r->integer(0, 2));
  m.faces = static_cast<std::size_t>(r->integer(0, 3));
  return std::optional<StoredMesh>(m);
}

Result<bool> PostgresJobStore::mesh_owned_by(const std::string& id, const std::string& owner) {
  auto c = pool_->take();
  auto r = c.exec("SELECT 1 FROM mesh_owners WHERE mesh_id = $1 AND owner = $2", PgParams().text(id).text(owner),
                  "check a mesh's owner");
  if (!r) return r.error();
  return r->rows() > 0;
}

Result<std::string> PostgresJobStore::mesh_bytes(const std::string& id) {
  auto c = pool_->take();
  auto r = c.exec("SELECT bytes FROM meshes WHERE id = $1", PgParams().text(id), "read a mesh");
  if (!r) return r.error();
  if (r->rows() == 0) return Error{ErrorCode::kNotFound, "unknown mesh '" + id.substr(0, 80) + "'"};
  return r->bytes(0, 0);
}

}  // namespace isocorr::jobs
