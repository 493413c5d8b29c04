// The isocorr command line, carried by two binaries: `isocorr`, which runs the in-process
// commands (match, eval, generate, render) without loading gRPC, and `isocorr-remote` beside
// it, which has every command, those that talk to isocorrd included. `isocorr` hands any other
// command line to `isocorr-remote` (the help and version too), so users only ever type
// `isocorr`, whose local runs skip loading gRPC's libraries (what that saves: docs/algorithm.md,
// Speed).
#pragma once

#include <utility>
#include <vector>

#include "commands.h"

namespace isocorr::cli {

// What only isocorr-remote registers: the remote subcommands and `match --server`.
struct RemoteCommands {
  void (*add_commands)(CLI::App& app, std::vector<std::pair<CLI::App*, Runner>>& out) = nullptr;
  RemoteMatch match = nullptr;
};

// Parses the command line and runs its subcommand; `remote` null: the in-process commands
// only. Returns the exit code (exit_codes.h).
int run_cli(int argc, char** argv, const RemoteCommands* remote);

// True unless the command line is an in-process command (argv[1] is match, eval, generate or
// render) with no --server anywhere: those are all `isocorr` runs itself.
bool needs_remote(int argc, char** argv);

// Replaces this process by isocorr-remote from this binary's own directory, with the same
// arguments. Returns only when that fails: exit code 5 and one line on stderr naming the file.
int exec_remote(char** argv);

}  // namespace isocorr::cli
