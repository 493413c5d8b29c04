// Subcommands of the isocorr CLI. Each registers its options on the app and returns the
// function that runs it once the command line is parsed (returning the exit code).
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "isocorr/matching/match_options.h"

namespace isocorr::cli {

using Runner = std::function<int()>;

// --max-generations' help, for match and submit alike (its 0 is ga_generations' choice).
inline std::string max_generations_help() {
  return "Upper bound on GA generations (0: " + std::to_string(kGenerationsBeforeAdaptive) +
         " when adaptive sampling follows, else " + std::to_string(GaOptions{}.max_generations) + ")";
}
struct MatchArgs;
// Runs a parsed `match --server ...` (null in a binary without the remote commands).
using RemoteMatch = int (*)(MatchArgs& args, CLI::App& app);

Runner add_match_command(CLI::App& app, RemoteMatch remote);
Runner add_eval_command(CLI::App& app);
Runner add_generate_command(CLI::App& app);
Runner add_render_command(CLI::App& app);
// upload, submit, watch, get, cancel, list (need --server) and geodesics (isocorr-remote only).
void add_remote_commands(CLI::App& app, std::vector<std::pair<CLI::App*, Runner>>& out);

}  // namespace isocorr::cli
