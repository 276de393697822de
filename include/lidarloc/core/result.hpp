#pragma once
/// @file
/// Error reporting without exceptions (docs/conventions.md).
///
/// Core algorithms return rich `<Algo>Result` structs with their own status enum. Code that can
/// fail for reasons best described in words — file parsers, parameter validation — returns
/// `Status` (ok or an error code plus a message naming the file, line/byte and cause), or
/// `Result<T>` (a value or such an error). Neither throws; both work with -fno-exceptions.

#include <string>
#include <utility>

#include "lidarloc/core/assert.hpp"

namespace lidarloc {

enum class ErrorCode {
  ok = 0,
  invalid_argument,   ///< a parameter is out of its documented range
  io_error,           ///< the file could not be opened or read
  parse_error,        ///< the content does not follow the format
  unsupported,        ///< valid format, but a variant lidarloc does not handle
  out_of_range,       ///< a declared size or index exceeds what the data holds
  empty_input,        ///< nothing to work on
};

inline const char* to_string(ErrorCode c) {
  switch (c) {
    case ErrorCode::ok: return "ok";
    case ErrorCode::invalid_argument: return "invalid_argument";
    case ErrorCode::io_error: return "io_error";
    case ErrorCode::parse_error: return "parse_error";
    case ErrorCode::unsupported: return "unsupported";
    case ErrorCode::out_of_range: return "out_of_range";
    case ErrorCode::empty_input: return "empty_input";
  }
  return "unknown";
}

/// Success, or an error code with a human-readable message. Allocates only on error.
class Status {
 public:
  Status() = default;
  Status(ErrorCode code, std::string message) : code_(code), message_(std::move(message)) {}
  static Status success() { return {}; }

  bool ok() const { return code_ == ErrorCode::ok; }
  explicit operator bool() const { return ok(); }
  ErrorCode code() const { return code_; }
  const std::string& message() const { return message_; }

 private:
  ErrorCode code_ = ErrorCode::ok;
  std::string message_;
};

/// A value of type T, or a failed Status. Accessing value() of a failed result is a programming
/// error (asserted), so check ok() first.
template <typename T>
class Result {
 public:
  Result(T value) : value_(std::move(value)) {}  // NOLINT: implicit by design, like std::optional
  Result(Status error) : status_(std::move(error)) {
    LIDARLOC_ASSERT(!status_.ok(), "Result built from a success Status without a value");
  }
  Result(ErrorCode code, std::string message) : Result(Status(code, std::move(message))) {}

  bool ok() const { return status_.ok(); }
  explicit operator bool() const { return ok(); }
  const Status& status() const { return status_; }
  const std::string& error_message() const { return status_.message(); }

  T& value() & {
    LIDARLOC_ASSERT(ok(), "value() of a failed Result");
    return value_;
  }
  const T& value() const& {
    LIDARLOC_ASSERT(ok(), "value() of a failed Result");
    return value_;
  }
  T&& value() && {
    LIDARLOC_ASSERT(ok(), "value() of a failed Result");
    return std::move(value_);
  }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

 private:
  Status status_;
  T value_{};
};

}  // namespace lidarloc
