// Test helpers: the real isocorrd as a child process, and meshes as OFF bytes.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "isocorr/mesh/mesh.h"
#include "isocorr/mesh/mesh_io.h"
#include "isocorr/mesh/procedural_shapes.h"
#include "isocorr/v1/correspondence.grpc.pb.h"

extern char** environ;

namespace isocorr::testing {

// The mesh as OFF bytes, to send inline.
inline std::string off_bytes(const TriangleMesh& m) { return mesh_to_off_text(m); }

// A job matching the procedural creature at rest to its pose `pose_b`, both sent inline.
inline v1::SubmitJobRequest creature_job(unsigned level, double pose_b, unsigned samples, std::uint64_t seed = 7) {
  v1::SubmitJobRequest r;
  r.mutable_source()->mutable_inline_mesh()->set_format(v1::MESH_FORMAT_OFF);
  r.mutable_source()->mutable_inline_mesh()->set_data(off_bytes(make_creature({.subdivisions = level})));
  r.mutable_target()->mutable_inline_mesh()->set_format(v1::MESH_FORMAT_OFF);
  r.mutable_target()->mutable_inline_mesh()->set_data(off_bytes(make_creature({.subdivisions = level, .pose = pose_b})));
  r.mutable_options()->set_samples(samples);
  r.mutable_options()->set_seed(seed);
  return r;
}

// The daemon as a child process on port 0, with its own data directory (or `data_dir`, which
// is then kept). Stopped with SIGTERM when the object goes, unless it was killed.
class Daemon {
 public:
  explicit Daemon(std::vector<std::string> extra = {}, std::filesystem::path data_dir = {}) {
    using namespace std::chrono_literals;
    namespace fs = std::filesystem;
    dir_ = fs::temp_directory_path() / ("isocorrd_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter_++));
    fs::create_directories(dir_);
    data_dir_ = data_dir.empty() ? dir_ / "data" : data_dir;
    const fs::path port_file = dir_ / "port";
    std::vector<std::string> args = {ISOCORRD_BINARY, "--listen",   "127.0.0.1:0",      "--port-file",
                                     port_file.string(), "--data-dir", data_dir_.string(), "--grace-seconds", "2"};
    args.insert(args.end(), extra.begin(), extra.end());
    std::vector<char*> argv;
    for (auto& s : args) argv.push_back(s.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 2, (dir_ / "log").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
    EXPECT_EQ(posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ), 0);
    posix_spawn_file_actions_destroy(&actions);
    for (int i = 0; i < 400 && port_ == 0 && running(); ++i) {
      std::ifstream in(port_file);
      if (!(in >> port_)) port_ = 0;
      if (port_ == 0) std::this_thread::sleep_for(25ms);
    }
    if (port_ != 0) {
      channel_ = grpc::CreateChannel("127.0.0.1:" + std::to_string(port_), grpc::InsecureChannelCredentials());
    }
  }
  ~Daemon() {
    if (pid_ > 0) {
      EXPECT_EQ(stop(), 0);
    }
    std::filesystem::remove_all(dir_);
  }
  bool started() const { return port_ != 0; }
  int port() const { return port_; }
  pid_t pid() const { return pid_; }
  // The daemon's resident memory (VmRSS), bytes; 0 when it cannot be read.
  std::size_t rss_bytes() const {
    std::ifstream in("/proc/" + std::to_string(pid_) + "/status");
    for (std::string line; std::getline(in, line);) {
      if (line.rfind("VmRSS:", 0) == 0) return std::stoull(line.substr(6)) * 1024;  // "VmRSS:  1234 kB"
    }
    return 0;
  }
  // SIGTERM and wait; the exit code.
  int stop() {
    if (pid_ <= 0) return exit_code_;
    channel_.reset();
    ::kill(pid_, SIGTERM);
    return reap();
  }
  // SIGTERM without waiting: the daemon drains while the test goes on.
  void begin_stop() const { ::kill(pid_, SIGTERM); }
  // SIGKILL: no shutdown at all.
  void kill9() {
    channel_.reset();
    ::kill(pid_, SIGKILL);
    reap();
  }
  // Waits for a daemon that exits by itself (a start-up error); its exit code.
  int wait_exit() { return reap(); }
  std::string log() const {
    std::ifstream in(dir_ / "log");
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  std::shared_ptr<grpc::Channel> channel() const { return channel_; }
  std::unique_ptr<v1::Correspondence::Stub> stub() const {
    if (!channel_) {
      ADD_FAILURE() << "the daemon did not start:\n" << log();
      // A channel to nowhere: calls fail with UNAVAILABLE instead of crashing the test.
      return v1::Correspondence::NewStub(grpc::CreateChannel("127.0.0.1:1", grpc::InsecureChannelCredentials()));
    }
    return v1::Correspondence::NewStub(channel_);
  }
  bool alive() const { return pid_ > 0 && ::kill(pid_, 0) == 0; }

 private:
  bool running() {
    int status = 0;
    if (pid_ > 0 && waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    }
    return pid_ > 0;
  }
  int reap() {
    if (pid_ <= 0) return exit_code_;
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
    exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return exit_code_;
  }
  static inline int counter_ = 0;
  std::filesystem::path dir_, data_dir_;
  pid_t pid_ = -1;
  int port_ = 0;
  int exit_code_ = 0;
  std::shared_ptr<grpc::Channel> channel_;
};

}  // namespace isocorr::testing
