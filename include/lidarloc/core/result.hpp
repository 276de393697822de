#pragma once
/// @file
/// Error reporting without exceptions (docs/conventions.md, "The algorithm protocol").
///
/// Algorithms return small `<Algo>Result` structs with their own status enum and static reason
/// text. Code that fails for reasons best described in words — file parsers — returns `Status`
/// (ok or an error code plus a message naming the file, line/byte and cause), or `Result<T>` (a
/// value or such an error). `validate(params)` turns a parameter struct's `invalid_reason()` into
/// a Status for callers that want one. Nothing here throws; all of it works with -fno-exceptions.
///
/// Heap: a Status allocates only for its message, i.e. only on error. Thread safety: value types.

#include <string>
#include <utility>

#include "lidarloc/core/assert.hpp"
#include "lidarloc/core/enum.hpp"

namespace lidarloc {

/// ok first, then the error kinds.
#define LIDARLOC_ERROR_CODE(X)                                                               \
  X(ok)                                                                                      \
  X(invalid_argument) /* a parameter is out of its documented range */                      \
  X(io_error)         /* the file could not be opened or read */                            \
  X(parse_error)      /* the content does not follow the format */                          \
  X(unsupported)      /* valid format, but a variant lidarloc does not handle */            \
  X(out_of_range)     /* a declared size or index exceeds what the data holds */            \
  X(empty_input)      /* nothing to work on */
LIDARLOC_ENUM(ErrorCode, int, LIDARLOC_ERROR_CODE)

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

/// A parameter struct's validation as a Status: ok when `params.invalid_reason()` is nullptr,
/// otherwise ErrorCode::invalid_argument with that text (which names the struct, the field and
/// its rule). The protocol's one validation spelling is the member `invalid_reason()`; this is
/// only its Status form, for callers that collect errors as Status (command-line tools, loaders).
template <typename Params>
Status validate(const Params& params) {
  if (const char* why = params.invalid_reason()) return {ErrorCode::invalid_argument, why};
  return {};
}

}  // namespace lidarloc
