#include "cli.h"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <string_view>

#include "exit_codes.h"
#include "heap_tuning.h"

namespace isocorr::cli {

int run_cli(int argc, char** argv, const RemoteCommands* remote) {
  tune_heap_for_short_process();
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
  std::map<CLI::App*, Runner> runners;
  auto add = [&](auto register_command) {
    const std::size_t before = app.get_subcommands({}).size();
    auto runner = register_command();
    runners[app.get_subcommands({})[before]] = std::move(runner);
  };
  add([&] { return add_match_command(app, remote ? remote->match : nullptr); });
  add([&] { return add_eval_command(app); });
  add([&] { return add_generate_command(app); });
  add([&] { return add_render_command(app); });
  if (remote) {
    std::vector<std::pair<CLI::App*, Runner>> more;
    remote->add_commands(app, more);
    for (auto& [sub, run] : more) runners[sub] = std::move(run);
  }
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
    return kExitUsage;
  }
  for (auto& [sub, run] : runners) {
    if (sub->parsed()) {
      try {
        return run();
      } catch (const std::exception& e) {
        std::cerr << "isocorr: internal error: " << e.what() << '\n';
        return exit_code_for(ErrorCode::kInternal);
      }
    }
  }
  return kExitUsage;
}

bool needs_remote(int argc, char** argv) {
  if (argc < 2) return true;
  const std::string_view command = argv[1];
  if (command != "match" && command != "eval" && command != "generate" && command != "render") return true;
  for (int i = 2; i < argc; ++i) {
    const std::string_view arg = argv[i];
    if (arg == "--server" || arg.starts_with("--server=")) return true;
  }
  return false;
}

int exec_remote(char** argv) {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  const std::filesystem::path remote = (ec ? std::filesystem::path(argv[0]) : self).parent_path() / "isocorr-remote";
  execv(remote.c_str(), argv);
  return report_error(Error{ErrorCode::kIo, "cannot run " + remote.string() + " (" + std::strerror(errno) +
                                                "): commands that talk to a server, and --help, need it beside isocorr"});
}

}  // namespace isocorr::cli
