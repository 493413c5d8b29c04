// Error values returned by core's public API. No exception escapes core: every fallible
// function returns Result<T> (a value or an Error naming the problem).
#pragma once

#include <string>
#include <utility>
#include <variant>

namespace isocorr {

// Error categories; the service maps each to one gRPC status, the CLI to one exit code.
enum class ErrorCode {
  kInvalidArgument,    // bad mesh, bad options, malformed data supplied by the caller
  kNotFound,           // a named file or object does not exist
  kIo,                 // the operating system failed to read or write
  kResourceExhausted,  // a configured limit was exceeded
  kCancelled,          // the caller cancelled the work
  kDeadlineExceeded,   // the caller's deadline passed
  kUnauthenticated,    // the caller did not prove who it is (a missing or unknown token)
  kUnavailable,        // the service cannot take the work now (shutting down); try elsewhere or later
  kInternal,           // a bug: an invariant of core itself did not hold
};

// Stable lower-case name of a code ("invalid_argument", ...), for logs and JSON.
const char* error_code_name(ErrorCode code);

struct Error {
  ErrorCode code = ErrorCode::kInternal;
  std::string message;  // names the problem: which file, which face, which value
};

// A value of type T or an Error. Minimal stand-in for C++23 std::expected.
template <typename T>
class Result {
 public:
  Result(T value) : data_(std::move(value)) {}          // NOLINT(google-explicit-constructor)
  Result(Error error) : data_(std::move(error)) {}      // NOLINT(google-explicit-constructor)

  bool ok() const { return std::holds_alternative<T>(data_); }
  explicit operator bool() const { return ok(); }

  T& value() & { return std::get<T>(data_); }
  const T& value() const& { return std::get<T>(data_); }
  T&& value() && { return std::get<T>(std::move(data_)); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }

  const Error& error() const { return std::get<Error>(data_); }

 private:
  std::variant<T, Error> data_;
};

// Result of a function that returns nothing but may fail.
struct Ok {};
using Status = Result<Ok>;

inline Error invalid_argument(std::string message) {
  return Error{ErrorCode::kInvalidArgument, std::move(message)};
}

}  // namespace isocorr
