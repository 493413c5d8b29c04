// isocorrd: the isocorr correspondence daemon (gRPC).
#include <grpc/grpc.h>
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>

#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <thread>

#include "isocorr/jobs/job_manager.h"
#include "isocorr/jobs/mesh_store.h"
#include "isocorr/jobs/pg_connection.h"
#include "isocorr/jobs/postgres_job_store.h"
#include "isocorr/jobs/shape_cache.h"
#include "isocorr/jobs/sqlite_job_store.h"
#include "isocorr/server/correspondence_service.h"
#include "isocorr/server/server_metrics.h"
#include "isocorr/server/token_table.h"
#include "isocorr/server/upload_spool.h"

namespace {

using namespace isocorr::jobs;
using namespace isocorr::server;
using isocorr::Error;
using isocorr::ErrorCode;
using isocorr::Result;

struct DaemonArgs {
  std::string listen = "127.0.0.1:50051";
  std::string port_file, data_dir = "isocorr-data", server_id;  // "": the data directory's own
  unsigned workers = 0;
  std::size_t queue_size = 256, cache_mb = 1024, max_message_mb = 16, max_upload_mb = 512, max_samples = 1000;
  std::size_t max_vertices = 2'000'000, max_jobs_per_client = 64, max_job_memory_mb = 4096;
  double grace_seconds = 30;
  std::string tls_cert, tls_key, tls_client_ca, tokens_file, metrics_listen, metrics_port_file;
  double retention_hours = 168;
  std::size_t retention_mb = 1024;
  std::size_t max_uploads_mb = 0;  // 0: --max-upload-mb
  double upload_idle_seconds = 60;
  std::size_t receive_window_kib = 4096;
  bool check_flags = false;
  std::string database;      // "": SQLite in --data-dir; else a PostgreSQL URI (the shared queue)
  double lease_seconds = 15;
};

// Writes the port alone on a line, atomically (a reader never sees half a file).
bool write_port_file(const std::string& path, int port) {
  const std::string temporary = path + ".tmp";
  {
    std::ofstream out(temporary, std::ios::trunc);
    out << port << '\n';
    if (!out) return false;
  }
  std::error_code ec;
  std::filesystem::rename(temporary, path, ec);
  return !ec;
}


// Every flag of isocorrd, into `a` (CLI11 checks the ranges: configuration errors are fatal at
// start-up).
void add_flags(CLI::App& app, DaemonArgs& a) {
  app.add_option("--listen", a.listen, "Address to listen on (HOST:PORT; port 0 picks a free one)")->capture_default_str();
  app.add_option("--port-file", a.port_file, "Write the chosen port here, alone on a line, once calls are accepted");
  app.add_option("--data-dir", a.data_dir, "Directory for stored meshes")->capture_default_str();
  app.add_option("--workers", a.workers, "Worker threads running jobs (0: one per core)")->capture_default_str();
  app.add_option("--queue-size", a.queue_size, "Queued jobs at most; more get RESOURCE_EXHAUSTED")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1} << 20))
      ->capture_default_str();
  app.add_option("--cache-mb", a.cache_mb, "Memory for cached per-mesh geodesics (MiB)")->capture_default_str();
  app.add_option("--max-message-mb", a.max_message_mb, "Largest gRPC message accepted (MiB)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1024}))
      ->capture_default_str();
  app.add_option("--max-upload-mb", a.max_upload_mb, "Largest mesh upload (MiB)")->capture_default_str();
  app.add_option("--max-uploads-mb", a.max_uploads_mb,
                 "Uploads in progress at most, by their declared sizes (MiB; spooled to DATA_DIR/spool, each read "
                 "back once when complete); more get RESOURCE_EXHAUSTED. 0: --max-upload-mb")
      ->capture_default_str();
  app.add_option("--upload-idle-seconds", a.upload_idle_seconds, "An upload that sends nothing for this long is dropped")
      ->check(CLI::Range(0.1, 86400.0))
      ->capture_default_str();
  app.add_option("--receive-window-kib", a.receive_window_kib,
                 "Bytes one call may send ahead of what the daemon has read (KiB; HTTP/2 stream window, fixed "
                 "instead of gRPC's growing estimate): a busy daemon holds at most this much of each upload in "
                 "memory; one call moves at most this much per network round trip")
      ->check(CLI::Range(std::size_t{64}, std::size_t{1} << 20))
      ->capture_default_str();
  app.add_option("--max-samples", a.max_samples, "Largest N a job may ask for")->capture_default_str();
  app.add_option("--max-vertices", a.max_vertices, "Largest mesh accepted (vertices)")->capture_default_str();
  app.add_option("--max-jobs-per-client", a.max_jobs_per_client,
                 "Queued + running jobs of one client (token, else host) at most; more get RESOURCE_EXHAUSTED")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1} << 20))
      ->capture_default_str();
  app.add_option("--max-job-memory-mb", a.max_job_memory_mb,
                 "Jobs whose memory estimate is above this (MiB) get RESOURCE_EXHAUSTED before they run")
      ->check(CLI::Range(std::size_t{16}, std::size_t{1} << 24))
      ->capture_default_str();
  app.add_option("--grace-seconds", a.grace_seconds, "On SIGTERM/SIGINT: how long running jobs may finish")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  app.add_option("--server-id", a.server_id,
                 "Prefix of this server's job ids: unique among the servers a client uses; a DNS label (with "
                 "several servers behind dns:///NAME:PORT, the pod name: jobs are found at ID.NAME). Default: "
                 "an id drawn at random when the data directory is new and kept in it")
      ->check([](const std::string& id) -> std::string {
        const bool label = !id.empty() && id.size() <= 63 && id.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789-") == std::string::npos &&
                           id.front() != '-' && id.back() != '-';
        return label ? "" : "a server id is 1-63 lower-case letters, digits and inner '-' (a DNS label)";
      })
      ->capture_default_str();
  app.add_option("--tls-cert", a.tls_cert, "Server certificate (PEM): serve TLS");
  app.add_option("--tls-key", a.tls_key, "Server private key (PEM)");
  app.add_option("--tls-client-ca", a.tls_client_ca, "CA (PEM) that client certificates must chain to: mutual TLS");
  app.add_option("--tokens", a.tokens_file, "File of 'NAME TOKEN [WEIGHT]' lines: every isocorr.v1 call needs a token (health and reflection do not); WEIGHT (default 1): the client's fair share of the workers within a priority");
  app.add_option("--metrics-listen", a.metrics_listen,
                 "Serve Prometheus metrics over HTTP at HOST:PORT/metrics (port 0 picks a free one)");
  app.add_option("--metrics-port-file", a.metrics_port_file, "Write the metrics port here, alone on a line");
  app.add_option("--retention-hours", a.retention_hours, "Finished jobs are kept this long")->capture_default_str();
  app.add_option("--retention-mb", a.retention_mb, "and, newest first, up to this much of stored results")
      ->capture_default_str();
  app.add_option("--database", a.database,
                 "PostgreSQL URI (postgresql://USER:PASSWORD@HOST:PORT/DB): every daemon given the same database "
                 "serves one shared queue (jobs, results, events and meshes in the database); without it, SQLite "
                 "in --data-dir. Also $ISOCORR_DATABASE (keeps the password off the command line)")
      ->envname("ISOCORR_DATABASE");
  app.add_option("--lease-seconds", a.lease_seconds,
                 "With --database: a running job's lease, renewed every third of it; a daemon that dies loses its "
                 "jobs to the others this long after")
      ->check(CLI::Range(1.0, 3600.0))
      ->capture_default_str();
  app.add_flag("--check-flags", a.check_flags,
               "Only parse and check the flags, print the configuration and exit (0: valid); for images and manifests");
}

// Blocks SIGTERM and SIGINT in this thread and every thread started after it: they are taken
// only by sigwait (main, at the end). Returns the set to wait on.
sigset_t block_stop_signals() {
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  return signals;
}

// The job store: PostgreSQL with --database (`shared` set), else SQLite in --data-dir;
// retention applied, and the server id: --server-id or the store's own (written into `a`). The
// error says why the daemon cannot start (the database's URI with its password blanked).
Result<std::unique_ptr<JobStore>> open_job_store(DaemonArgs& a, PostgresJobStore** shared) {
  Result<std::unique_ptr<JobStore>> store = Error{ErrorCode::kInternal, "no store"};
  *shared = nullptr;
  if (!a.database.empty()) {
    const unsigned workers = a.workers == 0 ? std::thread::hardware_concurrency() : a.workers;
    auto pg = PostgresJobStore::open(a.database, {.connections = workers + 4});
    if (!pg) return pg.error();
    spdlog::info("job store: PostgreSQL {} (schema version {}), a shared queue", (*pg)->redacted_uri(),
                 PostgresJobStore::schema_version());
    *shared = pg->get();
    store = std::unique_ptr<JobStore>(std::move(*pg));
  } else {
    auto sqlite = SqliteJobStore::open(a.data_dir);
    if (!sqlite) return sqlite.error();
    store = std::unique_ptr<JobStore>(std::move(*sqlite));
  }
  if (auto dropped = (*store)->apply_retention(a.retention_hours * 3600, std::uint64_t{a.retention_mb} << 20);
      dropped && *dropped > 0) {
    spdlog::info("retention: {} finished jobs forgotten", *dropped);
  }
  if (a.server_id.empty()) {
    auto id = (*store)->server_id();
    if (!id) return id.error();
    a.server_id = *id;
  }
  return store;
}

// --tokens' table (nullopt without the flag); the error says why it cannot be read.
Result<std::optional<TokenTable>> load_tokens(const DaemonArgs& a) {
  if (a.tokens_file.empty()) return std::optional<TokenTable>();
  auto loaded = TokenTable::load(a.tokens_file);
  if (!loaded) return loaded.error();
  spdlog::info("token authentication on: {} clients", loaded->size());
  return std::optional<TokenTable>(std::move(*loaded));
}

// Plain, TLS (--tls-cert, --tls-key) or mutual TLS (and --tls-client-ca); the error names the
// file that cannot be read.
Result<std::shared_ptr<grpc::ServerCredentials>> server_credentials(const DaemonArgs& a) {
  if (a.tls_cert.empty() && a.tls_key.empty()) return grpc::InsecureServerCredentials();
  const auto read = [](const std::string& path, std::string* out) {
    std::ifstream in(path);
    std::stringstream s;
    s << in.rdbuf();
    *out = s.str();
    return static_cast<bool>(in) && !out->empty();
  };
  grpc::SslServerCredentialsOptions ssl;
  grpc::SslServerCredentialsOptions::PemKeyCertPair pair;
  if (!read(a.tls_cert, &pair.cert_chain) || !read(a.tls_key, &pair.private_key)) {
    return isocorr::invalid_argument("--tls-cert and --tls-key must both name readable PEM files");
  }
  ssl.pem_key_cert_pairs.push_back(pair);
  if (!a.tls_client_ca.empty()) {
    if (!read(a.tls_client_ca, &ssl.pem_root_certs)) {
      return isocorr::invalid_argument("cannot read --tls-client-ca " + a.tls_client_ca);
    }
    ssl.client_certificate_request = GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY;
  }
  spdlog::info("TLS on{}", a.tls_client_ca.empty() ? "" : " (client certificates required)");
  return grpc::SslServerCredentials(ssl);
}

// The gRPC server with `service`, health checks and reflection, listening on --listen; `port`
// gets the bound port. Null (or port 0) when it cannot listen.
std::unique_ptr<grpc::Server> start_grpc_server(const DaemonArgs& a, std::shared_ptr<grpc::ServerCredentials> credentials,
                                                CorrespondenceService& service, int& port) {
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  builder.AddListeningPort(a.listen, std::move(credentials), &port);
  builder.SetMaxReceiveMessageSize(static_cast<int>(a.max_message_mb << 20));
  builder.SetMaxSendMessageSize(static_cast<int>(a.max_message_mb << 20));
  // A fixed stream window: gRPC's bandwidth-delay probe would grow it with the peer's sending
  // rate, so the uploads of a daemon too busy to read them could fill its memory.
  builder.AddChannelArgument(GRPC_ARG_HTTP2_BDP_PROBE, 0);
  builder.AddChannelArgument(GRPC_ARG_HTTP2_STREAM_LOOKAHEAD_BYTES, static_cast<int>(a.receive_window_kib << 10));
  builder.RegisterService(&service);
  return builder.BuildAndStart();
}

// Serves /metrics on --metrics-listen, reading `jobs` at each scrape, and writes
// --metrics-port-file. False (logged) when either fails.
bool serve_metrics(const DaemonArgs& a, ServerMetrics& metrics, const JobManager& jobs) {
  if (auto s = metrics.serve(a.metrics_listen, [&jobs] { return jobs.live_counts(); }); !s) {
    spdlog::error("cannot start: {}", s.error().message);
    return false;
  }
  if (!a.metrics_port_file.empty() && !write_port_file(a.metrics_port_file, metrics.port())) {
    spdlog::error("cannot write the metrics port file {}", a.metrics_port_file);
    return false;
  }
  spdlog::info("metrics on port {} at /metrics", metrics.port());
  return true;
}

// After SIGTERM/SIGINT: health says NOT_SERVING (overall and for the service by name), new jobs
// are refused as UNAVAILABLE, so clients and balancers go elsewhere; running jobs get
// --grace-seconds, then every watcher gets its job's final event and the server stops.
void drain(const DaemonArgs& a, grpc::Server& server, JobManager& jobs, CorrespondenceService& service) {
  server.GetHealthCheckService()->SetServingStatus(false);
  jobs.shutdown(std::chrono::milliseconds(static_cast<long long>(a.grace_seconds * 1000)));
  // Cancelled jobs stop at their next check (a Dijkstra run, a generation): wait for their final
  // events, so that every watcher gets one.
  if (!jobs.wait_idle(std::chrono::seconds(10))) spdlog::warn("a job did not stop within 10 s of its cancel");
  spdlog::info("jobs drained");
  service.stop_watches();
  // By now jobs are drained and watch streams end within their 200 ms wait; what is left are
  // unary calls of a few milliseconds. gRPC waits until the deadline for every open client
  // connection (even an idle one), so a short deadline keeps the stop quick.
  server.Shutdown(std::chrono::system_clock::now() + std::chrono::milliseconds(500));
}

int cannot_start(const Error& error) {
  spdlog::error("cannot start: {}", error.message);
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  DaemonArgs a;
  CLI::App app{"isocorrd: the isocorr correspondence daemon (gRPC)"};
  add_flags(app, a);
  CLI11_PARSE(app, argc, argv);
  if (a.check_flags) {
    std::string config = app.config_to_str(true, false);
    // The database URI's password is never printed.
    if (!a.database.empty()) {
      for (auto at = config.find(a.database); at != std::string::npos; at = config.find(a.database, at + 1)) {
        config.replace(at, a.database.size(), redact_database_uri(a.database));
      }
    }
    std::printf("%s", config.c_str());
    return 0;
  }
  // Logs go to stderr (containers and service managers collect it), one line per event.
  spdlog::set_default_logger(spdlog::stderr_color_mt("isocorrd"));
  sigset_t signals = block_stop_signals();

  std::error_code ec;
  std::filesystem::create_directories(a.data_dir, ec);
  if (ec) {
    spdlog::error("cannot create data directory {}: {}", a.data_dir, ec.message());
    return 1;
  }
  PostgresJobStore* shared = nullptr;
  auto store = open_job_store(a, &shared);
  if (!store) return cannot_start(store.error());
  std::vector<std::string> recovery;
  const MeshLimits mesh_limits{.max_bytes = a.max_upload_mb << 20, .max_vertices = a.max_vertices,
                               .max_faces = 2 * a.max_vertices + 1024};
  std::unique_ptr<MeshStore> mesh_store = shared ? std::make_unique<MeshStore>(*shared, mesh_limits)
                                                 : std::make_unique<MeshStore>(a.data_dir, mesh_limits, &recovery);
  MeshStore& meshes = *mesh_store;
  ShapeCache cache(a.cache_mb << 20);
  ServerMetrics metrics;
  ServerMetrics* counted = a.metrics_listen.empty() ? nullptr : &metrics;
  auto tokens = load_tokens(a);
  if (!tokens) return cannot_start(tokens.error());
  std::map<std::string, double> share_weights;
  if (*tokens) {
    for (const auto& [name, weight] : (*tokens)->weights()) share_weights[client_quota_key(name)] = weight;
  }
  JobManager jobs(meshes, cache, **store,
                  {.workers = a.workers, .queue_size = a.queue_size, .max_samples = a.max_samples,
                   .max_jobs_per_client = a.max_jobs_per_client, .max_job_bytes = a.max_job_memory_mb << 20,
                   .server_id = a.server_id, .share_weights = std::move(share_weights), .metrics = counted,
                   .start_workers = false, .lease_seconds = a.lease_seconds},
                  &recovery);
  for (const auto& line : recovery) spdlog::info("{}", line);
  // Scrapes read `jobs`: the HTTP server stops before `jobs` goes, whichever way main returns.
  struct StopMetrics {
    ServerMetrics& m;
    ~StopMetrics() { m.stop(); }
  } stop_metrics{metrics};
  UploadSpool uploads(std::filesystem::path(a.data_dir) / "spool",
                      {.max_bytes_in_flight = (a.max_uploads_mb ? a.max_uploads_mb : a.max_upload_mb) << 20,
                       .idle_timeout = std::chrono::milliseconds(static_cast<long long>(a.upload_idle_seconds * 1000))});
  CorrespondenceService service(jobs, meshes, uploads, a.max_upload_mb << 20, *tokens ? &**tokens : nullptr, counted);
  auto credentials = server_credentials(a);
  if (!credentials) return cannot_start(credentials.error());

  int port = 0;
  std::unique_ptr<grpc::Server> server = start_grpc_server(a, std::move(*credentials), service, port);
  if (!server || port == 0) {
    spdlog::error("cannot listen on {}", a.listen);
    return 1;
  }
  if (counted && !serve_metrics(a, metrics, jobs)) return 1;
  // Listening, with its TLS files and tokens: now recovered and new jobs may run.
  jobs.start();
  // Health answers for the service by name too (grpc.health.v1 with service set).
  server->GetHealthCheckService()->SetServingStatus(isocorr::v1::Correspondence::service_full_name(), true);
  if (!a.port_file.empty() && !write_port_file(a.port_file, port)) {
    spdlog::error("cannot write the port file {}", a.port_file);
    return 1;
  }
  spdlog::info("isocorrd {} listening on port {} (workers {}, queue {}, cache {} MiB, data {})", a.server_id, port,
               a.workers == 0 ? std::thread::hardware_concurrency() : a.workers, a.queue_size, a.cache_mb, a.data_dir);

  int received = 0;
  sigwait(&signals, &received);
  spdlog::info("signal {}: draining (running jobs get {} s)", received, a.grace_seconds);
  drain(a, *server, jobs, service);
  spdlog::info("isocorrd stopped");
  return 0;
}
