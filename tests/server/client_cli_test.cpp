// The isocorr client against a real daemon: same outputs as in-process, scripts' names.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "../command_run.h"

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

using Outcome = isocorr::testing::CommandResult;
using isocorr::testing::slurp;

class ClientCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("isocorr_client_cli_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    ASSERT_EQ(run({"generate", "creature", path("a.off"), "--level", "3"}).code, 0);
    ASSERT_EQ(run({"generate", "creature", path("b.off"), "--level", "3", "--pose", "0.7"}).code, 0);
    const std::string cmd = std::string(ISOCORRD_BINARY) + " --listen 127.0.0.1:0 --port-file '" + path("port") +
                            "' --data-dir '" + path("data") + "' 2>'" + path("daemon.log") + "' & echo $! > '" +
                            path("pid") + "'";
    ASSERT_EQ(std::system(cmd.c_str()), 0);
    for (int i = 0; i < 200 && port_.empty(); ++i) {
      std::ifstream in(path("port"));
      std::getline(in, port_);
      if (port_.empty()) std::this_thread::sleep_for(25ms);
    }
    ASSERT_FALSE(port_.empty());
    server_ = "127.0.0.1:" + port_;
  }
  static void TearDownTestSuite() {
    const pid_t pid = std::stoi(slurp(path("pid")));
    kill(pid, SIGTERM);
    for (int i = 0; i < 200 && kill(pid, 0) == 0; ++i) std::this_thread::sleep_for(25ms);
    fs::remove_all(dir_);
  }
  static Outcome run(const std::vector<std::string>& args) {
    return isocorr::testing::run_command(ISOCORR_BINARY, args, dir_);
  }
  static std::string path(const std::string& name) { return (dir_ / name).string(); }
  static std::string data_lines(const std::string& file) {
    std::istringstream in(slurp(file));
    std::string line, out;
    while (std::getline(in, line)) {
      if (line.rfind("#", 0) != 0) out += line + "\n";
    }
    return out;
  }
  static inline fs::path dir_;
  static inline std::string port_, server_;
};

TEST_F(ClientCli, MatchThroughTheServerWritesWhatInProcessMatchWrites) {
  Outcome local = run({"match", path("a.off"), path("b.off"), "--samples", "30", "--seed", "5", "--pairs", path("l.pairs")});
  ASSERT_EQ(local.code, 0) << local.err;
  Outcome remote = run({"--server", server_, "match", path("a.off"), path("b.off"), "--samples", "30", "--seed", "5",
                    "--pairs", path("r.pairs"), "--json", path("r.json")});
  ASSERT_EQ(remote.code, 0) << remote.err;
  EXPECT_EQ(data_lines(path("r.pairs")), data_lines(path("l.pairs")));
  EXPECT_NE(slurp(path("r.json")).find("\"job_id\""), std::string::npos);
}

// Drops what differs by nature between a local run and a job: times, paths, where it ran.
nlohmann::json comparable(nlohmann::json j) {
  for (const char* key : {"times", "job_id", "server"}) j.erase(key);
  for (const char* side : {"source", "target"}) {
    for (const char* key : {"path", "mesh_id", "description"}) j[side].erase(key);
  }
  return j;
}

// One result schema: the JSON of a match through a daemon has every field of the in-process
// JSON, with the same values (times and paths aside), for a full match and for landmarks.
TEST_F(ClientCli, JsonThroughTheServerAgreesWithInProcessJsonOnEveryField) {
  for (const std::vector<std::string>& extra : {std::vector<std::string>{}, std::vector<std::string>{"--landmarks"},
                                               std::vector<std::string>{"--no-adaptive", "--geodesics", "dijkstra"}}) {
    std::vector<std::string> local_args = {"match", path("a.off"), path("b.off"), "--samples", "30", "--seed", "3",
                                           "--json", path("agree_local.json")};
    local_args.insert(local_args.end(), extra.begin(), extra.end());
    std::vector<std::string> remote_args = {"--server", server_, "match", path("a.off"), path("b.off"), "--samples",
                                            "30", "--seed", "3", "--json", path("agree_remote.json")};
    remote_args.insert(remote_args.end(), extra.begin(), extra.end());
    Outcome local = run(local_args);
    ASSERT_EQ(local.code, 0) << local.err;
    Outcome remote = run(remote_args);
    ASSERT_EQ(remote.code, 0) << remote.err;
    const auto l = comparable(nlohmann::json::parse(slurp(path("agree_local.json"))));
    const auto r = comparable(nlohmann::json::parse(slurp(path("agree_remote.json"))));
    EXPECT_EQ(l, r) << "extra options: " << (extra.empty() ? "none" : extra.front()) << "\ndiff: "
                    << nlohmann::json::diff(l, r).dump(1);
    EXPECT_GT(l.at("matches").size(), 0u);
  }
}

// Lines of JSON, one event each, then the result: what a pipeline pipes into its logger.
std::vector<nlohmann::json> json_lines(const std::string& text) {
  std::vector<nlohmann::json> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(nlohmann::json::parse(line));
  return out;
}

void expect_event_stream(const std::vector<nlohmann::json>& lines, const std::string& first_event) {
  ASSERT_GE(lines.size(), 5u);
  EXPECT_EQ(lines.front().at("event"), first_event);
  EXPECT_EQ(lines.back().at("event"), "result");
  EXPECT_EQ(lines.back().at("state"), "succeeded");
  EXPECT_EQ(lines.back().at("seed"), 5);
  EXPECT_EQ(lines[lines.size() - 2].at("event"), "finished");
  std::size_t generations = 0, sweeps = 0;
  std::uint64_t last = 0;
  for (std::size_t i = 0; i + 1 < lines.size(); ++i) {
    const auto& l = lines[i];
    if (l.at("event") == "submitted") continue;
    if (l.at("event") != "snapshot") {
      EXPECT_GT(l.at("sequence").get<std::uint64_t>(), last);
      last = l.at("sequence").get<std::uint64_t>();
    }
    generations += l.at("event") == "generation" ? 1 : 0;
    sweeps += l.at("event") == "adaptive_sweep" ? 1 : 0;
    if (l.at("event") == "generation") {
      EXPECT_TRUE(l.contains("best_d_iso") && l.contains("phase"));
    }
  }
  EXPECT_GT(generations, 0u);
  EXPECT_GT(sweeps, 0u);
}

TEST_F(ClientCli, EventsAreJsonLinesEndingWithTheResult) {
  Outcome match = run({"--server", server_, "match", path("a.off"), path("b.off"), "--samples", "30", "--seed", "5",
                       "--events"});
  ASSERT_EQ(match.code, 0) << match.err;
  expect_event_stream(json_lines(match.out), "snapshot");
  Outcome submitted = run({"--server", server_, "submit", path("a.off"), path("b.off"), "--samples", "30", "--seed",
                           "5", "--watch", "--events"});
  ASSERT_EQ(submitted.code, 0) << submitted.err;
  const auto lines = json_lines(submitted.out);
  expect_event_stream(lines, "submitted");
  const std::string id = lines.front().at("job_id");
  Outcome watched = run({"--server", server_, "watch", id, "--events"});
  ASSERT_EQ(watched.code, 0) << watched.err;
  const auto replay = json_lines(watched.out);
  ASSERT_GE(replay.size(), 3u);
  EXPECT_EQ(replay.front().at("event"), "snapshot");
  EXPECT_EQ(replay.front().at("state"), "succeeded");
  EXPECT_EQ(replay.back().at("event"), "result");
  EXPECT_EQ(replay.back().at("job_id"), id);
  Outcome local = run({"match", path("a.off"), path("b.off"), "--events"});
  EXPECT_EQ(local.code, 3);
  EXPECT_NE(local.err.find("--server"), std::string::npos) << local.err;
}

// The dense map through the service is the local one, vertex for vertex.
TEST_F(ClientCli, DenseMapThroughTheServerIsTheLocalOne) {
  Outcome local = run({"match", path("a.off"), path("b.off"), "--samples", "30", "--seed", "5", "--dense",
                       path("l.dense"), "--quiet"});
  ASSERT_EQ(local.code, 0) << local.err;
  Outcome remote = run({"--server", server_, "match", path("a.off"), path("b.off"), "--samples", "30", "--seed", "5",
                        "--dense", path("r.dense"), "--quiet"});
  ASSERT_EQ(remote.code, 0) << remote.err;
  const std::string lines = data_lines(path("l.dense"));
  EXPECT_EQ(std::count(lines.begin(), lines.end(), '\n'), 642) << "every source vertex (level 3: 642)";
  EXPECT_EQ(data_lines(path("r.dense")), lines);
  Outcome refused = run({"--server", server_, "match", path("a.off"), path("b.off"), "--landmarks", "--dense",
                         path("x.dense")});
  EXPECT_EQ(refused.code, 3) << refused.err;
}

TEST_F(ClientCli, SubmitPrintsOnlyTheJobIdAndGetWritesTheSameFiles) {
  Outcome submit = run({"--server", server_, "submit", path("a.off"), path("b.off"), "--samples", "30", "--seed", "5"});
  ASSERT_EQ(submit.code, 0) << submit.err;
  std::string id = submit.out;
  while (!id.empty() && id.back() == '\n') id.pop_back();
  EXPECT_EQ(id.find('\n'), std::string::npos);
  EXPECT_FALSE(id.empty());
  Outcome watch = run({"--server", server_, "watch", id, "-q"});
  EXPECT_EQ(watch.code, 0) << watch.err;
  Outcome get = run({"--server", server_, "get", id, "--pairs", path("g.pairs"), "--json", path("g.json")});
  EXPECT_EQ(get.code, 0) << get.err;
  Outcome local = run({"match", path("a.off"), path("b.off"), "--samples", "30", "--seed", "5", "--pairs", path("l2.pairs")});
  ASSERT_EQ(local.code, 0);
  EXPECT_EQ(data_lines(path("g.pairs")), data_lines(path("l2.pairs")));
  Outcome list = run({"--server", server_, "list"});
  EXPECT_EQ(list.code, 0);
  EXPECT_NE(list.out.find(id), std::string::npos);
}

TEST_F(ClientCli, HealthAsksTheStandardHealthService) {
  Outcome r = run({"--server", server_, "health"});
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out, "SERVING\n");
  r = run({"--server", "127.0.0.1:1", "health", "--timeout", "1"});
  EXPECT_NE(r.code, 0);
}

TEST_F(ClientCli, ErrorsMapToExitCodes) {
  Outcome r = run({"--server", server_, "get", "no-such-job"});
  EXPECT_EQ(r.code, 4);
  EXPECT_EQ(r.err.rfind("isocorr: ", 0), 0u);
  r = run({"--server", server_, "submit", path("a.off"), path("b.off"), "--samples", "100000"});
  EXPECT_EQ(r.code, 6) << r.err;
  std::ofstream(path("bad.off")) << "OFF\n3 1 0\n0 0 0\n";
  r = run({"--server", server_, "upload", path("bad.off")});
  EXPECT_EQ(r.code, 3) << r.err;
  r = run({"--server", "127.0.0.1:1", "list"});
  EXPECT_EQ(r.code, 5) << r.err;
  EXPECT_NE(r.err.find("cannot reach the server"), std::string::npos);
  r = run({"list"});
  EXPECT_EQ(r.code, 3);
  EXPECT_NE(r.err.find("--server"), std::string::npos);
  // Tuning the service does not take is refused, not silently ignored.
  r = run({"--server", server_, "match", path("a.off"), path("b.off"), "--candidates", "3"});
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("--candidates is not available with --server"), std::string::npos) << r.err;
}

TEST_F(ClientCli, GeodesicMatricesCanBeSubmittedInsteadOfMeshes) {
  ASSERT_EQ(run({"geodesics", path("a.off"), "-n", "30", "-o", path("a.geodesics.json")}).code, 0);
  ASSERT_EQ(run({"geodesics", path("b.off"), "-n", "30", "-o", path("b.geodesics.json")}).code, 0);
  Outcome submit = run({"--server", server_, "submit", path("a.geodesics.json"), path("b.geodesics.json"), "-n", "30",
                    "--no-adaptive"});
  ASSERT_EQ(submit.code, 0) << submit.err;
  std::string id = submit.out.substr(0, submit.out.find('\n'));
  Outcome watch = run({"--server", server_, "watch", id, "-q", "--pairs", path("m.pairs")});
  EXPECT_EQ(watch.code, 0) << watch.err;
  EXPECT_FALSE(data_lines(path("m.pairs")).empty());
  // Adaptive sampling needs meshes.
  Outcome refused = run({"--server", server_, "submit", path("a.geodesics.json"), path("b.geodesics.json"), "-n", "30"});
  EXPECT_EQ(refused.code, 3);
  EXPECT_NE(refused.err.find("adaptive sampling needs meshes"), std::string::npos) << refused.err;
}

}  // namespace
