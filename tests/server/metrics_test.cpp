// The daemon's Prometheus endpoint, scraped over HTTP (curl) while jobs wait, run and end.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "daemon_process.h"
#include "isocorr/mesh/procedural_shapes.h"

namespace isocorr {
namespace {

namespace fs = std::filesystem;
namespace v1 = ::isocorr::v1;
using namespace std::chrono_literals;
using testing::Daemon;

std::string scrape(int port) {
  const std::string cmd = "curl -sf http://127.0.0.1:" + std::to_string(port) + "/metrics";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return "";
  std::string out;
  char buffer[4096];
  for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, p)) > 0;) out.append(buffer, n);
  pclose(p);
  return out;
}

// The value of the sample named exactly `series` (name{labels}), or -1 when it is absent.
double value_of(const std::string& text, const std::string& series) {
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(series + " ", 0) == 0) return std::stod(line.substr(series.size() + 1));
  }
  return -1;
}

v1::SubmitJobRequest job(unsigned level, unsigned samples, std::uint32_t generations, int priority = 0) {
  v1::SubmitJobRequest r = testing::creature_job(level, 0.6, samples);
  r.mutable_options()->set_max_generations(generations);
  r.mutable_options()->set_priority(priority);
  return r;
}

TEST(Metrics, TheNumbersMoveAsJobsWaitRunAndEnd) {
  const fs::path dir = fs::temp_directory_path() / ("isocorr_metrics_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path port_file = dir / "metrics.port";
  Daemon d({"--workers", "1", "--metrics-listen", "127.0.0.1:0", "--metrics-port-file", port_file.string()});
  ASSERT_TRUE(d.started()) << d.log();
  int port = 0;
  std::ifstream(port_file) >> port;
  ASSERT_GT(port, 0);
  auto stub = d.stub();
  std::string text = scrape(port);
  ASSERT_FALSE(text.empty()) << "no answer at /metrics";
  EXPECT_EQ(value_of(text, "isocorr_running_jobs"), 0);
  EXPECT_EQ(value_of(text, "isocorr_queue_depth{priority=\"0\"}"), 0);

  // One job runs (long), two wait at different priorities.
  std::vector<std::string> ids;
  for (const auto& [samples, priority] : std::vector<std::pair<unsigned, int>>{{150, 0}, {20, 5}, {20, 0}}) {
    grpc::ClientContext ctx;
    v1::Job submitted;
    ASSERT_TRUE(stub->SubmitJob(&ctx, job(4, samples, 100000, priority), &submitted).ok());
    ids.push_back(submitted.job_id());
  }
  for (int i = 0; i < 200 && value_of(text = scrape(port), "isocorr_running_jobs") != 1; ++i) std::this_thread::sleep_for(25ms);
  EXPECT_EQ(value_of(text, "isocorr_running_jobs"), 1) << text;
  EXPECT_EQ(value_of(text, "isocorr_queue_depth{priority=\"5\"}"), 1) << text;
  EXPECT_EQ(value_of(text, "isocorr_queue_depth{priority=\"0\"}"), 1) << text;
  for (const auto& id : ids) {
    grpc::ClientContext ctx;
    v1::CancelJobRequest c;
    c.set_job_id(id);
    v1::Job j;
    EXPECT_TRUE(stub->CancelJob(&ctx, c, &j).ok());
  }

  // Two jobs on the same meshes succeed (the second from the cache); one request is refused;
  // one mesh is uploaded.
  for (int k = 0; k < 2; ++k) {
    grpc::ClientContext ctx;
    auto reader = stub->SubmitAndWatch(&ctx, job(2, 20, 50));
    v1::JobEvent e, last;
    while (reader->Read(&e)) last = e;
    ASSERT_TRUE(reader->Finish().ok());
    EXPECT_EQ(last.finished().state(), v1::JOB_STATE_SUCCEEDED);
  }
  {
    auto bad = job(2, 20, 50);
    bad.mutable_options()->set_deadline_seconds(-1);
    grpc::ClientContext ctx;
    v1::Job j;
    EXPECT_EQ(stub->SubmitJob(&ctx, bad, &j).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  }
  const std::string mesh = testing::off_bytes(make_creature({.subdivisions = 1}));
  {
    grpc::ClientContext ctx;
    v1::MeshRef ref;
    auto writer = stub->UploadMesh(&ctx, &ref);
    v1::UploadMeshRequest part;
    part.mutable_header()->set_format(v1::MESH_FORMAT_OFF);
    part.mutable_header()->set_size_bytes(mesh.size());
    writer->Write(part);
    part.set_chunk(mesh);
    writer->Write(part);
    writer->WritesDone();
    ASSERT_TRUE(writer->Finish().ok());
  }
  for (int i = 0; i < 200 && value_of(text = scrape(port), "isocorr_jobs_finished_total{state=\"cancelled\"}") < 3; ++i) {
    std::this_thread::sleep_for(25ms);
  }
  EXPECT_EQ(value_of(text, "isocorr_jobs_finished_total{state=\"cancelled\"}"), 3) << text;
  EXPECT_EQ(value_of(text, "isocorr_jobs_finished_total{state=\"succeeded\"}"), 2) << text;
  EXPECT_EQ(value_of(text, "isocorr_running_jobs"), 0);
  EXPECT_EQ(value_of(text, "isocorr_queue_depth{priority=\"5\"}"), 0);
  EXPECT_EQ(value_of(text, "isocorr_rejected_requests_total{code=\"INVALID_ARGUMENT\"}"), 1) << text;
  EXPECT_EQ(value_of(text, "isocorr_upload_bytes_total"), static_cast<double>(mesh.size()));
  EXPECT_GE(value_of(text, "isocorr_cache_hits_total"), 2) << "the second job found both shapes";
  EXPECT_GE(value_of(text, "isocorr_cache_misses_total"), 2);
  EXPECT_GT(value_of(text, "isocorr_cache_bytes"), 0);
  EXPECT_GT(value_of(text, "isocorr_ga_generations_total"), 0);
  EXPECT_GE(value_of(text, "isocorr_phase_seconds_count{phase=\"genetic_algorithm\"}"), 2) << text;
  EXPECT_GE(value_of(text, "isocorr_phase_seconds_count{phase=\"geodesics\"}"), 1) << text;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace isocorr
