// isocorr: sparse isometric shape correspondence from the command line (cli.h: the in-process
// commands run here, every other command line in isocorr-remote).
#include "cli.h"

int main(int argc, char** argv) {
  if (isocorr::cli::needs_remote(argc, argv)) return isocorr::cli::exec_remote(argv);
  return isocorr::cli::run_cli(argc, argv, nullptr);
}
