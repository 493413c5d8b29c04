// Service throughput and progress latency, measured (never asserted):
//   isocorr_bench_service [SOURCE TARGET] [--jobs K] [--clients C] [--samples N]
// Without meshes it uses a generated creature pair (level 5, 10242 vertices).
//
// 1. In-process: K jobs one after another with match_prepared on already prepared shapes
//    (cached geodesics), two threads each, as `isocorr match` runs them.
// 2. Through the service (the daemon's own classes, on a real gRPC port): C clients submit and
//    watch K jobs together on the same two meshes (uploaded once, geodesics cached), seeds
//    differing per job. Throughput ratio = service jobs/s over in-process jobs/s.
// 3. Progress latency: for every generation event, the client's receive time minus the time
//    the server stamped on it; p50 and p99.
// 4. Streaming cost: the GA seconds per generation of jobs that are watched against jobs that
//    nobody watches (submitted, then polled with GetJob).
//
// With --database URI --watch-elsewhere, a second daemon (its own JobManager, connection pool and
// service on another port, no workers) serves the watchers: jobs are submitted to the first and
// watched on the second, so the progress latency is that of events of a job running on daemon A
// reaching a watcher on daemon B through the database. --notify off makes both daemons poll
// (every --poll-ms) instead of listening for PostgreSQL's NOTIFY.
#include <CLI/CLI.hpp>
#include <grpcpp/grpcpp.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <numeric>
#include <chrono>
#include <cstdio>
#include <future>
#include <mutex>
#include <sstream>
#include <thread>

#include "isocorr/server/correspondence_service.h"
#include "isocorr/matching/correspondence.h"
#include "isocorr/mesh/mesh_io.h"
#include "bench_util.h"
#include "isocorr/mesh/mesh_io.h"
#include "isocorr/mesh/procedural_shapes.h"
#include "isocorr/jobs/job_manager.h"
#include "isocorr/jobs/postgres_job_store.h"
#include "isocorr/jobs/sqlite_job_store.h"
#include "isocorr/jobs/mesh_store.h"
#include "isocorr/jobs/shape_cache.h"
#include "isocorr/server/upload_spool.h"

namespace {

namespace v1 = ::isocorr::v1;
using isocorr::bench::percentile;
using Clock = std::chrono::steady_clock;

double now_unix() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}



}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"isocorr service benchmark"};
  std::string source_path, target_path;
  unsigned jobs = 32, clients = 16, samples = 100;
  app.add_option("source", source_path, "Source mesh (default: generated creature)");
  app.add_option("target", target_path, "Target mesh");
  app.add_option("--jobs", jobs, "Jobs per measurement")->capture_default_str();
  app.add_option("--clients", clients, "Concurrent clients")->capture_default_str();
  app.add_option("--samples", samples, "N")->capture_default_str();
  std::string database, data_dir;
  app.add_option("--database", database, "Run the service on this PostgreSQL database (the shared queue) instead of SQLite");
  app.add_option("--data-dir", data_dir, "SQLite: keep the jobs in DIR/jobs.sqlite3 (default: a store that keeps nothing)");
  bool watch_elsewhere = false, notify = true;
  unsigned poll_ms = 1000;
  app.add_flag("--watch-elsewhere", watch_elsewhere, "With --database: watch every job on a second daemon");
  app.add_option("--notify", notify, "With --database: listen for NOTIFY (on) or only poll (off)")
      ->transform(CLI::CheckedTransformer(std::map<std::string, bool>{{"on", true}, {"off", false}}));
  app.add_option("--poll-ms", poll_ms, "With --database: how often idle workers and remote watchers look")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (watch_elsewhere && database.empty()) {
    std::fprintf(stderr, "isocorr_bench_service: --watch-elsewhere needs --database\n");
    return 2;
  }
  spdlog::set_level(spdlog::level::warn);  // the daemon's per-job log lines would drown the figures

  std::string bytes[2];
  if (source_path.empty()) {
    bytes[0] = isocorr::mesh_to_off_text(isocorr::make_creature({.subdivisions = 5}));
    bytes[1] = isocorr::mesh_to_off_text(isocorr::make_creature({.subdivisions = 5, .pose = 0.8}));
  } else {
    for (int k = 0; k < 2; ++k) {
      std::ifstream in(k == 0 ? source_path : target_path, std::ios::binary);
      std::ostringstream s;
      s << in.rdbuf();
      bytes[k] = s.str();
    }
  }
  auto source = isocorr::read_mesh_from_memory(bytes[0], isocorr::MeshFormat::kOff, "source");
  auto target = isocorr::read_mesh_from_memory(bytes[1], isocorr::MeshFormat::kOff, "target");
  if (!source || !target) {
    std::fprintf(stderr, "isocorr_bench_service: %s\n", (!source ? source : target).error().message.c_str());
    return 3;
  }

  // 1. In-process.
  isocorr::MatchOptions preparation;  // as the daemon prepares a job's meshes (the defaults' geodesics)
  preparation.samples = samples;
  auto prepared = isocorr::prepare_pair(*source, *target, preparation);
  if (!prepared) return 3;
  auto t0 = Clock::now();
  for (unsigned j = 0; j < jobs; ++j) {
    isocorr::MatchOptions o;
    o.samples = samples;
    o.seed = 1000 + j;
    auto r = isocorr::match_prepared(prepared->first, prepared->second, o);
    if (!r) return 70;
  }
  const double local_seconds = std::chrono::duration<double>(Clock::now() - t0).count();

  // 2. The service on a real port.
  using namespace isocorr::jobs;
  using namespace isocorr::server;
  std::unique_ptr<JobStore> store;
  std::unique_ptr<MeshStore> mesh_store;
  if (!database.empty()) {
    auto pg = PostgresJobStore::open(database, {.connections = std::thread::hardware_concurrency() + 4});
    if (!pg) {
      std::fprintf(stderr, "%s\n", pg.error().message.c_str());
      return 3;
    }
    mesh_store = std::make_unique<MeshStore>(**pg, MeshLimits{});
    store = std::move(*pg);
  } else {
    if (!data_dir.empty()) std::filesystem::create_directories(data_dir);
    store = std::move(SqliteJobStore::open(data_dir).value());  // "": nothing kept
    mesh_store = std::make_unique<MeshStore>(std::filesystem::path{}, MeshLimits{});
  }
  MeshStore& meshes = *mesh_store;
  std::printf("job store: %s\n", database.empty() ? (data_dir.empty() ? "SQLite (keeps nothing)" : "SQLite")
                                                  : "PostgreSQL (shared queue)");
  ShapeCache cache(std::size_t{2} << 30);
  JobManagerOptions options;
  options.queue_size = 4096;
  options.max_jobs_per_client = 1 << 20;
  options.notifications = notify;
  options.poll_interval = std::chrono::milliseconds(poll_ms);
  JobManager manager(meshes, cache, *store, options);
  UploadSpool uploads({}, {.max_bytes_in_flight = std::size_t{1} << 30});
  CorrespondenceService service(manager, meshes, uploads, std::size_t{1} << 30);
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
  builder.SetMaxReceiveMessageSize(256 << 20);
  builder.RegisterService(&service);
  auto server = builder.BuildAndStart();
  auto channel = grpc::CreateChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials());
  auto stub = v1::Correspondence::NewStub(channel);
  // Daemon B for --watch-elsewhere: the same database through its own pool, no workers.
  std::unique_ptr<JobStore> store_b;
  std::unique_ptr<MeshStore> meshes_b;
  std::unique_ptr<ShapeCache> cache_b;
  std::unique_ptr<JobManager> manager_b;
  std::unique_ptr<CorrespondenceService> service_b;
  std::unique_ptr<grpc::Server> server_b;
  std::shared_ptr<grpc::Channel> watch_channel = channel;
  if (watch_elsewhere) {
    auto pg = PostgresJobStore::open(database, {.connections = 8});
    if (!pg) return 3;
    meshes_b = std::make_unique<MeshStore>(**pg, MeshLimits{});
    store_b = std::move(*pg);
    cache_b = std::make_unique<ShapeCache>(std::size_t{64} << 20);
    JobManagerOptions watcher_options = options;
    watcher_options.start_workers = false;
    manager_b = std::make_unique<JobManager>(*meshes_b, *cache_b, *store_b, watcher_options);
    service_b = std::make_unique<CorrespondenceService>(*manager_b, *meshes_b, uploads, std::size_t{1} << 30);
    grpc::ServerBuilder b;
    int port_b = 0;
    b.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port_b);
    b.RegisterService(service_b.get());
    server_b = b.BuildAndStart();
    watch_channel = grpc::CreateChannel("127.0.0.1:" + std::to_string(port_b), grpc::InsecureChannelCredentials());
    std::printf("watchers on a second daemon; %s, poll every %u ms\n", notify ? "LISTEN/NOTIFY" : "polling only",
                poll_ms);
  }
  std::string ids[2];
  for (int k = 0; k < 2; ++k) {
    ids[k] = isocorr::mesh_id_of(bytes[k]);
    auto put = meshes.put(bytes[k], isocorr::MeshFormat::kOff, "bench");
    if (!put) return 3;
  }
  auto job_request = [&](unsigned seed) {
    v1::SubmitJobRequest r;
    r.mutable_source()->set_mesh_id(ids[0]);
    r.mutable_target()->set_mesh_id(ids[1]);
    r.mutable_options()->set_samples(samples);
    r.mutable_options()->set_seed(seed);
    return r;
  };
  {  // warm the geodesics cache
    grpc::ClientContext ctx;
    auto reader = stub->SubmitAndWatch(&ctx, job_request(1));
    v1::JobEvent e;
    while (reader->Read(&e)) {
    }
    reader->Finish();
  }
  std::mutex m;
  std::vector<double> latencies;
  std::vector<double> watched_ga_per_generation;
  std::size_t failures = 0;
  t0 = Clock::now();
  std::vector<std::future<void>> workers;
  for (unsigned c = 0; c < clients; ++c) {
    workers.push_back(std::async(std::launch::async, [&, c] {
      auto my = v1::Correspondence::NewStub(channel);
      auto watcher = v1::Correspondence::NewStub(watch_channel);
      for (unsigned j = c; j < jobs; j += clients) {
        grpc::ClientContext ctx;
        std::unique_ptr<grpc::ClientReader<v1::JobEvent>> reader;
        if (watch_elsewhere) {
          grpc::ClientContext submit_ctx;
          v1::Job submitted;
          if (!my->SubmitJob(&submit_ctx, job_request(1000 + j), &submitted).ok()) {
            const std::lock_guard<std::mutex> lock(m);
            ++failures;
            continue;
          }
          v1::WatchJobRequest w;
          w.set_job_id(submitted.job_id());
          reader = watcher->WatchJob(&ctx, w);
        } else {
          reader = my->SubmitAndWatch(&ctx, job_request(1000 + j));
        }
        v1::JobEvent e;
        std::vector<double> mine;
        v1::Job last;
        while (reader->Read(&e)) {
          if (e.has_generation()) mine.push_back(now_unix() - e.time_unix());
          if (e.has_finished()) last = e.finished();
        }
        const bool ok = reader->Finish().ok() && last.state() == v1::JOB_STATE_SUCCEEDED;
        const std::lock_guard<std::mutex> lock(m);
        latencies.insert(latencies.end(), mine.begin(), mine.end());
        if (!ok) ++failures;
        if (ok && last.result().generations() > 0) {
          watched_ga_per_generation.push_back(last.result().times().genetic_algorithm() / last.result().generations());
        }
      }
    }));
  }
  for (auto& w : workers) w.get();
  const double service_seconds = std::chrono::duration<double>(Clock::now() - t0).count();

  // 4. Unwatched jobs: submitted together, polled.
  std::vector<std::string> unwatched;
  for (unsigned j = 0; j < jobs; ++j) {
    grpc::ClientContext ctx;
    v1::Job job;
    if (stub->SubmitJob(&ctx, job_request(1000 + j), &job).ok()) unwatched.push_back(job.job_id());
  }
  std::vector<double> quiet_ga_per_generation;
  for (const auto& id : unwatched) {
    for (;;) {
      grpc::ClientContext ctx;
      v1::GetJobRequest g;
      g.set_job_id(id);
      v1::Job job;
      if (!stub->GetJob(&ctx, g, &job).ok()) break;
      if (job.state() == v1::JOB_STATE_SUCCEEDED) {
        if (job.result().generations() > 0) {
          quiet_ga_per_generation.push_back(job.result().times().genetic_algorithm() / job.result().generations());
        }
        break;
      }
      if (job.state() == v1::JOB_STATE_FAILED || job.state() == v1::JOB_STATE_CANCELLED) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  manager.shutdown(std::chrono::milliseconds(0));
  server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(1));
  if (server_b) server_b->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(1));

  const auto mean = [](const std::vector<double>& v) {
    return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  };
  const double mean_watched = mean(watched_ga_per_generation), mean_quiet = mean(quiet_ga_per_generation);
  std::printf("mesh pair: %zu -> %zu vertices, N = %u, %u jobs, %u clients, %u hardware threads\n",
              source->n_vertices(), target->n_vertices(), samples, jobs, clients, std::thread::hardware_concurrency());
  std::printf("in-process (cached geodesics, 2 threads a job, one after another): %.2f s, %.2f jobs/s\n", local_seconds,
              jobs / local_seconds);
  std::printf("service (cached geodesics, one thread a job, one worker a core):   %.2f s, %.2f jobs/s, %zu failed\n",
              service_seconds, jobs / service_seconds, failures);
  std::printf("throughput ratio service / in-process: %.2f\n", local_seconds / service_seconds);
  std::printf("progress latency over %zu generation events: p50 %.1f ms, p99 %.1f ms, max %.1f ms\n", latencies.size(),
              1e3 * percentile(latencies, 0.5), 1e3 * percentile(latencies, 0.99), 1e3 * percentile(latencies, 1.0));
  std::printf("GA seconds per generation: watched %.3f ms, unwatched %.3f ms (streaming cost %+.1f%%)\n",
              1e3 * mean_watched, 1e3 * mean_quiet, mean_quiet > 0 ? 100 * (mean_watched / mean_quiet - 1) : 0.0);
  return failures == 0 ? 0 : 1;
}
