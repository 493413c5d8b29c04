// Many watchers on one job of a real daemon, measured (never asserted):
//   isocorr_bench_watchers ISOCORRD [--watchers W] [--level L] [--samples N]
// Runs the job once unwatched (its GA + adaptive sampling time is the reference, and it fills the
// geodesics cache), then again with W WatchJob streams open, and reports the daemon's thread
// count (idle and at peak), the progress latency of every generation and sweep event (the
// client's receive time minus the time the server stamped on it: p50, p99) and how much longer
// the watched job took.
#include <CLI/CLI.hpp>
#include <grpcpp/grpcpp.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "bench_util.h"
#include "isocorr/mesh/mesh_io.h"
#include "isocorr/mesh/procedural_shapes.h"
#include "isocorr/v1/correspondence.grpc.pb.h"

namespace {

namespace v1 = ::isocorr::v1;

int threads_of(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("Threads:", 0) == 0) return std::stoi(line.substr(8));
  }
  return 0;
}

double now_unix() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"isocorr: many watchers on one job of a real daemon"};
  std::string daemon;
  unsigned watchers = 200, level = 5, samples = 100;
  app.add_option("isocorrd", daemon, "Path of the isocorrd binary")->required();
  app.add_option("--watchers", watchers, "Streams watching the job")->capture_default_str();
  app.add_option("--level", level, "Creature subdivision level of the pair")->capture_default_str();
  app.add_option("--samples", samples, "N")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("isocorr_watchers_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const auto spawned = isocorr::bench::spawn_daemon(daemon, dir, {"--workers", "1"});
  const pid_t pid = spawned.pid;
  const int port = spawned.port;
  if (port == 0) return 1;
  const std::string address = "127.0.0.1:" + std::to_string(port);
  auto stub = v1::Correspondence::NewStub(grpc::CreateChannel(address, grpc::InsecureChannelCredentials()));
  v1::SubmitJobRequest request;
  request.mutable_source()->mutable_inline_mesh()->set_format(v1::MESH_FORMAT_OFF);
  request.mutable_source()->mutable_inline_mesh()->set_data(
      isocorr::mesh_to_off_text(isocorr::make_creature({.subdivisions = level})));
  request.mutable_target()->mutable_inline_mesh()->set_format(v1::MESH_FORMAT_OFF);
  request.mutable_target()->mutable_inline_mesh()->set_data(
      isocorr::mesh_to_off_text(isocorr::make_creature({.subdivisions = level, .pose = 0.7})));
  request.mutable_options()->set_samples(samples);

  const auto run_job = [&](std::uint64_t seed, unsigned streams, std::vector<double>* latency, int* peak) {
    request.mutable_options()->set_seed(seed);
    grpc::ClientContext ctx;
    v1::Job job;
    if (!stub->SubmitJob(&ctx, request, &job).ok()) return v1::JobResult{};
    std::mutex m;
    std::vector<std::thread> threads;
    for (unsigned w = 0; w < streams; ++w) {
      threads.emplace_back([&] {
        // A channel per watcher, as separate client processes would have.
        auto own = v1::Correspondence::NewStub(grpc::CreateChannel(address, grpc::InsecureChannelCredentials()));
        grpc::ClientContext wctx;
        v1::WatchJobRequest wr;
        wr.set_job_id(job.job_id());
        auto reader = own->WatchJob(&wctx, wr);
        v1::JobEvent e;
        std::vector<double> mine;
        while (reader->Read(&e)) {
          if (e.has_generation() || e.has_adaptive_iteration()) mine.push_back(1000 * (now_unix() - e.time_unix()));
        }
        (void)reader->Finish();
        const std::lock_guard<std::mutex> lock(m);
        latency->insert(latency->end(), mine.begin(), mine.end());
      });
    }
    v1::Job done;
    for (;;) {
      *peak = std::max(*peak, threads_of(pid));
      grpc::ClientContext gctx;
      v1::GetJobRequest g;
      g.set_job_id(job.job_id());
      if (stub->GetJob(&gctx, g, &done).ok() && done.state() >= v1::JOB_STATE_SUCCEEDED) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    for (auto& t : threads) t.join();
    return done.result();
  };
  std::vector<double> none, latency;
  int idle_peak = 0, peak = 0;
  const v1::JobResult unwatched = run_job(1, 0, &none, &idle_peak);
  const v1::JobResult watched = run_job(2, watchers, &latency, &peak);
  const auto work = [](const v1::JobResult& r) { return r.times().genetic_algorithm() + r.times().adaptive_sampling(); };
  std::printf("watchers %u: daemon threads %d unwatched, %d at peak; event latency p50 %.1f ms, p99 %.1f ms over %zu "
              "events; GA+AS %.2f s watched vs %.2f s unwatched (%+.0f%%)\n",
              watchers, idle_peak, peak, isocorr::bench::percentile(latency, 0.5),
              isocorr::bench::percentile(latency, 0.99), latency.size(), work(watched), work(unwatched),
              100 * (work(watched) / std::max(1e-9, work(unwatched)) - 1));
  kill(pid, SIGTERM);
  int status = 0;
  waitpid(pid, &status, 0);
  fs::remove_all(dir);
  return 0;
}
