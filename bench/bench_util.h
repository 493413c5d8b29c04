// Small helpers shared by the benchmark programs.
#pragma once

#include <fcntl.h>
#include <spawn.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace isocorr::bench {

// The q-quantile (0..1) of the values by rank, 0 for none. O(n log n).
inline double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

struct SpawnedDaemon {
  pid_t pid = 0;
  int port = 0;  // 0: it did not start listening within 10 s
};

// Starts the isocorrd binary on 127.0.0.1 (a free port) with DIR/data as its data directory and
// its log in DIR/daemon.log, plus `extra` flags; waits until it listens.
inline SpawnedDaemon spawn_daemon(const std::string& binary, const std::filesystem::path& dir,
                                  const std::vector<std::string>& extra) {
  std::vector<std::string> args = {binary, "--listen", "127.0.0.1:0", "--port-file", (dir / "port").string(),
                                   "--data-dir", (dir / "data").string()};
  args.insert(args.end(), extra.begin(), extra.end());
  std::vector<char*> argv;
  for (auto& s : args) argv.push_back(s.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 2, (dir / "daemon.log").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  SpawnedDaemon d;
  const bool spawned = posix_spawn(&d.pid, argv[0], &actions, nullptr, argv.data(), environ) == 0;
  posix_spawn_file_actions_destroy(&actions);
  if (!spawned) return {};
  for (int i = 0; i < 400 && d.port == 0; ++i) {
    std::ifstream in(dir / "port");
    if (!(in >> d.port)) d.port = 0;
    if (d.port == 0) std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
  return d;
}

}  // namespace isocorr::bench
