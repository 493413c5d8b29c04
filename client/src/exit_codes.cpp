#include "exit_codes.h"

#include <iostream>

namespace isocorr::cli {

int exit_code_for(ErrorCode code) {
  switch (code) {
    case ErrorCode::kInvalidArgument: return 3;
    case ErrorCode::kNotFound: return 4;
    case ErrorCode::kIo:
    case ErrorCode::kUnavailable: return 5;
    case ErrorCode::kResourceExhausted: return 6;
    case ErrorCode::kCancelled: return 7;
    case ErrorCode::kDeadlineExceeded: return 8;
    case ErrorCode::kUnauthenticated: return 9;
    case ErrorCode::kInternal: return 70;
  }
  return 70;
}

int report_error(const Error& error) {
  std::cerr << "isocorr: " << error.message << '\n';
  return exit_code_for(error.code);
}

}  // namespace isocorr::cli
