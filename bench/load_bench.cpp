// Load on a real daemon, measured (never asserted):
//   isocorr_bench_load ISOCORRD [--seconds S] [--clients C] [--seed K]
// C clients for S seconds, each repeatedly: submit-and-watch a job (70%), send a bad request
// (15%: a broken mesh, bad options, an unknown job) or submit and cancel (15%). Reports jobs
// completed, statuses by code, submit and end-to-end latency (p50/p99), jobs lost (accepted but
// never ended), and the daemon's peak resident memory (VmHWM).
#include <CLI/CLI.hpp>
#include <grpcpp/grpcpp.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <random>
#include <sstream>
#include <thread>

#include "bench_util.h"
#include "isocorr/mesh/mesh_io.h"
#include "isocorr/mesh/procedural_shapes.h"
#include "isocorr/v1/correspondence.grpc.pb.h"


namespace {

namespace v1 = ::isocorr::v1;
using isocorr::bench::percentile;
using Clock = std::chrono::steady_clock;



long peak_kb(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string key;
  long value = 0;
  while (in >> key) {
    if (key == "VmHWM:") {
      in >> value;
      return value;
    }
    std::getline(in, key);
  }
  return -1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"isocorr load benchmark against a real daemon"};
  std::string daemon;
  double seconds = 30;
  unsigned clients = 64;
  unsigned seed = 1;
  app.add_option("isocorrd", daemon, "Path of the isocorrd binary")->required();
  app.add_option("--seconds", seconds, "How long the clients run")->capture_default_str();
  app.add_option("--clients", clients, "Concurrent clients")->capture_default_str();
  app.add_option("--seed", seed, "Seed of the clients' choices")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("isocorr_load_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  // Every client here is one host (loopback): the per-client limit would count them as one.
  const auto spawned = isocorr::bench::spawn_daemon(daemon, dir, {"--queue-size", "512", "--max-jobs-per-client", "512"});
  const pid_t pid = spawned.pid;
  const int port = spawned.port;
  if (port == 0) return 1;
  auto channel = grpc::CreateChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials());
  const std::string a = isocorr::mesh_to_off_text(isocorr::make_creature({.subdivisions = 3}));
  const std::string b = isocorr::mesh_to_off_text(isocorr::make_creature({.subdivisions = 3, .pose = 0.7}));

  std::mutex m;
  std::map<std::string, std::size_t> codes;
  std::vector<double> submit_latency, job_latency;
  std::atomic<std::size_t> completed{0}, cancelled{0}, accepted{0}, lost{0};
  const auto until = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  std::vector<std::thread> threads;
  for (unsigned c = 0; c < clients; ++c) {
    threads.emplace_back([&, c] {
      std::mt19937 rng_engine(seed * 1000 + c);
      const auto rng = [&rng_engine] { return static_cast<std::uint32_t>(rng_engine()); };
      auto stub = v1::Correspondence::NewStub(channel);
      const auto count = [&](grpc::StatusCode code) {
        const std::lock_guard<std::mutex> lock(m);
        ++codes[std::to_string(static_cast<int>(code))];
      };
      while (Clock::now() < until) {
        const unsigned roll = rng() % 100;
        v1::SubmitJobRequest r;
        r.mutable_source()->mutable_inline_mesh()->set_format(v1::MESH_FORMAT_OFF);
        r.mutable_source()->mutable_inline_mesh()->set_data(a);
        r.mutable_target()->mutable_inline_mesh()->set_format(v1::MESH_FORMAT_OFF);
        r.mutable_target()->mutable_inline_mesh()->set_data(b);
        r.mutable_options()->set_samples(30 + rng() % 31);
        r.mutable_options()->set_seed(rng());
        if (roll < 15) {  // bad requests
          const unsigned kind = rng() % 3;
          grpc::ClientContext ctx;
          v1::Job job;
          grpc::Status st;
          if (kind == 0) {
            r.mutable_target()->mutable_inline_mesh()->set_data("OFF\n1000000000 1 0\n0 0 0\n");
            st = stub->SubmitJob(&ctx, r, &job);
          } else if (kind == 1) {
            r.mutable_options()->set_samples(1);
            st = stub->SubmitJob(&ctx, r, &job);
          } else {
            v1::GetJobRequest g;
            g.set_job_id("no-such-job");
            st = stub->GetJob(&ctx, g, &job);
          }
          count(st.error_code());
          continue;
        }
        const auto t0 = Clock::now();
        grpc::ClientContext ctx;
        v1::Job job;
        const grpc::Status st = stub->SubmitJob(&ctx, r, &job);
        const double submit_s = std::chrono::duration<double>(Clock::now() - t0).count();
        count(st.error_code());
        if (!st.ok()) continue;
        ++accepted;
        if (roll < 30) {  // cancel right away
          grpc::ClientContext cctx;
          v1::CancelJobRequest cancel;
          cancel.set_job_id(job.job_id());
          v1::Job after;
          count(stub->CancelJob(&cctx, cancel, &after).error_code());
        }
        grpc::ClientContext wctx;
        v1::WatchJobRequest w;
        w.set_job_id(job.job_id());
        auto reader = stub->WatchJob(&wctx, w);
        v1::JobEvent e;
        std::optional<v1::Job> last;
        while (reader->Read(&e)) {
          if (e.has_finished()) last = e.finished();
        }
        count(reader->Finish().error_code());
        const double total_s = std::chrono::duration<double>(Clock::now() - t0).count();
        if (!last) {
          ++lost;
        } else if (last->state() == v1::JOB_STATE_SUCCEEDED) {
          ++completed;
        } else if (last->state() == v1::JOB_STATE_CANCELLED) {
          ++cancelled;
        } else {
          ++lost;
        }
        const std::lock_guard<std::mutex> lock(m);
        submit_latency.push_back(submit_s);
        if (last && last->state() == v1::JOB_STATE_SUCCEEDED) job_latency.push_back(total_s);
      }
    });
  }
  for (auto& t : threads) t.join();
  const long peak = peak_kb(pid);
  kill(pid, SIGTERM);
  int status = 0;
  waitpid(pid, &status, 0);
  std::printf("%u clients for %.0f s against isocorrd (2 workers, creature pair of 642 vertices, N 30-60)\n", clients,
              seconds);
  std::printf("jobs accepted %zu, completed %zu, cancelled %zu, lost %zu\n", accepted.load(), completed.load(),
              cancelled.load(), lost.load());
  std::printf("statuses by gRPC code:");
  for (const auto& [code, n] : codes) std::printf("  %s: %zu", code.c_str(), n);
  std::printf("\nsubmit latency p50 %.1f ms, p99 %.1f ms; submit-to-result p50 %.2f s, p99 %.2f s\n",
              1e3 * percentile(submit_latency, 0.5), 1e3 * percentile(submit_latency, 0.99),
              percentile(job_latency, 0.5), percentile(job_latency, 0.99));
  std::printf("daemon peak resident memory %.1f MiB; exit status after SIGTERM %d\n",
              static_cast<double>(peak) / 1024.0,
              WIFEXITED(status) ? WEXITSTATUS(status) : -1);
  fs::remove_all(dir);
  return lost.load() == 0 && WIFEXITED(status) && WEXITSTATUS(status) == 0 ? 0 : 1;
}
