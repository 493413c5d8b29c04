// The one place where core errors become process exit codes (and one line on stderr).
#pragma once

#include "isocorr/util/status.h"

namespace isocorr::cli {

// 0 success; 2 bad command line; 3 invalid input (mesh, options, files); 4 not found;
// 5 I/O error (or the server cannot be reached); 6 resource limit; 7 cancelled; 8 deadline
// exceeded; 9 not authenticated (missing or unknown token); 70 internal error.
inline constexpr int kExitOk = 0;
inline constexpr int kExitUsage = 2;
int exit_code_for(ErrorCode code);

// Prints "isocorr: <message>" on stderr and returns the exit code for the error.
int report_error(const Error& error);

}  // namespace isocorr::cli
