// isocorr: sparse isometric shape correspondence from the command line.
#include <malloc.h>

#include <iostream>
#include <map>

#include <CLI/CLI.hpp>

#include "commands.h"
#include "exit_codes.h"

int main(int argc, char** argv) {
  // A short-lived process that frees and allocates blocks of up to tens of megabytes all the
  // time (mesh parsing, clustering, factorisations, rows): blocks below 32 MiB come from the
  // heap and are reused there instead of being mapped afresh and faulted in page by page; the
  // heap's top is still handed back beyond 8 MiB. What it buys and costs is measured in
  // docs/algorithm.md (Speed). The daemon keeps glibc's defaults.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 8 << 20);
  CLI::App app{"isocorr: sparse isometric correspondence between 3D shapes "
               "(genetic algorithm with adaptive sampling, Sahillioglu 2018)"};
  app.require_subcommand(1);
  app.add_option("--server", "isocorrd address (HOST:PORT): match runs there; upload, submit, watch, get, list "
                             "and cancel need it");
  app.add_option("--token", "Token for a server that requires one (default: $ISOCORR_TOKEN)");
  app.add_option("--tls-ca", "Talk TLS, verifying the server against this CA certificate (PEM)");
  app.add_option("--tls-cert", "Client certificate (PEM) for a server that requires one");
  app.add_option("--tls-key", "Client private key (PEM)");
  app.set_version_flag("--version", "isocorr 0.1.0");
  std::map<CLI::App*, isocorr::cli::Runner> runners;
  auto add = [&](isocorr::cli::Runner (*f)(CLI::App&)) {
    const std::size_t before = app.get_subcommands({}).size();
    auto runner = f(app);
    runners[app.get_subcommands({})[before]] = std::move(runner);
  };
  add(isocorr::cli::add_match_command);
  add(isocorr::cli::add_eval_command);
  add(isocorr::cli::add_generate_command);
  add(isocorr::cli::add_render_command);
  std::vector<std::pair<CLI::App*, isocorr::cli::Runner>> remote;
  isocorr::cli::add_remote_commands(app, remote);
  for (auto& [sub, run] : remote) runners[sub] = std::move(run);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "isocorr: " << e.what() << " (see isocorr --help)\n";
    return isocorr::cli::kExitUsage;
  }
  for (auto& [sub, run] : runners) {
    if (sub->parsed()) {
      try {
        return run();
      } catch (const std::exception& e) {
        std::cerr << "isocorr: internal error: " << e.what() << '\n';
        return 70;
      }
    }
  }
  return isocorr::cli::kExitUsage;
}
