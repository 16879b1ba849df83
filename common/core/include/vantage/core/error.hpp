#pragma once
// Error values for expected failures (returned, never thrown) and the two exception types of
// start-up: misconfiguration, and a middleware that cannot start.

#include <cstdint>
#include <expected>
#include <stdexcept>
#include <string>
#include <string_view>

namespace vantage {

enum class ErrorCode : std::uint8_t {
  kInvalidArgument = 1,  ///< a field out of range, non-finite, or inconsistent
  kOutOfRange = 2,       ///< a pose or point outside the workspace
  kVersionMismatch = 3,  ///< a delta or request for a version this process does not have
  kNotFound = 4,         ///< a file, key or item that does not exist
  kIoError = 5,          ///< reading or writing a file failed
  kFailed = 6,           ///< the algorithm ran and did not succeed (see the message)
  kTimeout = 7,          ///< a bounded wait or search ran out of time
};

std::string_view to_string(ErrorCode code);

struct Error {
  ErrorCode code = ErrorCode::kFailed;
  std::string message;

  std::string describe() const;
};

template <typename T>
using Expected = std::expected<T, Error>;

/// Shorthand for returning a failure: `return fail(ErrorCode::kInvalidArgument, "...");`
inline std::unexpected<Error> fail(ErrorCode code, std::string message) {
  return std::unexpected<Error>(Error{code, std::move(message)});
}

/// Thrown only at start-up for a bad configuration file or value; the message names the file,
/// the key and the offending value.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Thrown only at start-up when the middleware a process needs cannot start with a valid
/// configuration (a DDS participant, its publisher or subscriber, a type or topic in it): the
/// machine, not the input, is at fault. The process exits kExitDdsStartup (vantage/core/process.hpp).
class StartupError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace vantage
