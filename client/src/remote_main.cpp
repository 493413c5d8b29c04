// isocorr-remote: every isocorr command, those that talk to isocorrd included (cli.h). `isocorr`
// hands it the command lines it does not run itself; it also runs when called directly.
#include "cli.h"
#include "match_command.h"

int main(int argc, char** argv) {
  const isocorr::cli::RemoteCommands remote{isocorr::cli::add_remote_commands, isocorr::cli::run_remote_match};
  return isocorr::cli::run_cli(argc, argv, &remote);
}
