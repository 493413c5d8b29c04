# The job layer: queue, workers, event logs, the stores and the shape cache, in plain C++ types
# (job.h). It links the protocol's messages (stored rows are their bytes) but no gRPC: the
# service (server/) is a thin edge over it, and isocorr_jobs_tests builds and tests it alone.
add_library(isocorr_jobs STATIC
  src/event_log.cpp
  src/fair_share.cpp
  src/job.cpp
  src/job_conversion.cpp
  src/job_execution.cpp
  src/job_manager.cpp
  src/job_store.cpp
  src/mesh_store.cpp
  src/pg_connection.cpp
  src/postgres_job_store.cpp
  src/shape_cache.cpp
  src/sqlite_job_store.cpp
)
add_library(isocorr::jobs ALIAS isocorr_jobs)
target_include_directories(isocorr_jobs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(isocorr_jobs PUBLIC isocorr::core isocorr::schema
                                   PUBLIC PostgreSQL::PostgreSQL
                                   PRIVATE SQLite::SQLite3 OpenSSL::Crypto spdlog::spdlog isocorr_warnings)
