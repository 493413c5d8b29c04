// Running the project's binaries from tests as a user or a script would: arguments quoted,
// stdin empty, stdout and stderr captured through files in a scratch directory.
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace isocorr::testing {

struct CommandResult {
  int code = -1;  // exit code; -1 when killed by a signal
  std::string out, err;
};

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Runs `binary args...`; `scratch` holds the captured stdout/stderr files.
inline CommandResult run_command(const std::string& binary, const std::vector<std::string>& args,
                                 const std::filesystem::path& scratch) {
  std::string cmd = binary;
  for (const auto& a : args) cmd += " '" + a + "'";
  const auto out = scratch / "stdout.txt", err = scratch / "stderr.txt";
  cmd += " >'" + out.string() + "' 2>'" + err.string() + "' </dev/null";
  CommandResult r;
  const int status = std::system(cmd.c_str());
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

}  // namespace isocorr::testing
