// The job stores the job-layer tests run against: SQLite in a fresh directory, and PostgreSQL in
// a fresh database of the server $ISOCORR_TEST_DATABASE names (scripts/test.sh starts one with
// scripts/postgres.sh); without it the PostgreSQL cases skip with a message.
#pragma once

#include <gtest/gtest.h>
#include <libpq-fe.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>

#include "isocorr/jobs/mesh_store.h"
#include "isocorr/jobs/postgres_job_store.h"
#include "isocorr/jobs/sqlite_job_store.h"

namespace isocorr::jobs::testing {

inline const char* kSkipPostgres =
    "PostgreSQL tests need $ISOCORR_TEST_DATABASE (scripts/test.sh sets it from scripts/postgres.sh)";

// A database of its own on the test server: its URI, or "" when there is no server. The name is
// made of the process id and a counter (digits only: CREATE DATABASE takes no parameters).
inline std::string fresh_database() {
  const char* base = std::getenv("ISOCORR_TEST_DATABASE");
  if (!base || !*base) return "";
  static std::atomic<int> counter{0};
  const std::string name = "isocorr_t" + std::to_string(::getpid()) + "_" + std::to_string(counter++);
  PGconn* c = PQconnectdb(base);
  if (PQstatus(c) != CONNECTION_OK) {
    PQfinish(c);
    return "";
  }
  PQclear(PQexec(c, ("DROP DATABASE IF EXISTS " + name).c_str()));
  PGresult* r = PQexec(c, ("CREATE DATABASE " + name).c_str());
  const bool ok = PQresultStatus(r) == PGRES_COMMAND_OK;
  PQclear(r);
  PQfinish(c);
  if (!ok) return "";
  std::string uri(base);
  return uri.substr(0, uri.rfind('/') + 1) + name;
}

// One store and its meshes, for a parameter "sqlite" or "postgres".
struct TestStore {
  std::unique_ptr<JobStore> store;
  PostgresJobStore* postgres = nullptr;
  std::unique_ptr<MeshStore> meshes;
  std::string uri;  // postgres: the database (another manager may open it too)
  std::filesystem::path dir;
  ~TestStore() {
    meshes.reset();
    store.reset();
    if (!dir.empty()) std::filesystem::remove_all(dir);
  }
};

inline MeshLimits test_mesh_limits() { return {.max_bytes = 8 << 20, .max_vertices = 200000, .max_faces = 400000}; }

// Opens a store of `kind` on `uri` (postgres; "" for a fresh database). Null: skip (no server).
inline std::unique_ptr<TestStore> open_store(const std::string& kind, std::string uri = "") {
  auto out = std::make_unique<TestStore>();
  if (kind == "sqlite") {
    static std::atomic<int> counter{0};
    out->dir = std::filesystem::temp_directory_path() /
               ("isocorr_stores_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    std::filesystem::remove_all(out->dir);
    std::filesystem::create_directories(out->dir);
    out->store = std::move(SqliteJobStore::open(out->dir).value());
    out->meshes = std::make_unique<MeshStore>(out->dir, test_mesh_limits());
    return out;
  }
  out->uri = uri.empty() ? fresh_database() : uri;
  if (out->uri.empty()) return nullptr;
  auto pg = PostgresJobStore::open(out->uri, {.connections = 6});
  EXPECT_TRUE(pg) << pg.error().message;
  if (!pg) return nullptr;
  out->postgres = pg->get();
  out->meshes = std::make_unique<MeshStore>(**pg, test_mesh_limits());
  out->store = std::move(*pg);
  return out;
}

}  // namespace isocorr::jobs::testing
