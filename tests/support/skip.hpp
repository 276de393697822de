#pragma once
// Honest skips. A test that cannot run what it is for — a dataset file, a built tool or the
// contract checker is absent — calls LIDARLOC_SKIP: the skip is counted, and the test executable
// then exits with kSkipReturnCode instead of 0 (catch_main.cpp), which ctest reports as SKIPPED
// (SKIP_RETURN_CODE in tests/CMakeLists.txt), never as passed. In strict mode
// (LIDARLOC_STRICT=1 in the environment; CI sets it when the datasets are present) such a skip is
// a failure. LIDARLOC_SKIP_OPTIONAL is for a part the build configured out (an optional
// dependency such as libzstd or OpenCV): counted and reported, but never a failure.

#include <cstdlib>
#include <cstring>

#include <catch2/catch.hpp>

namespace lidarloc::test {

/// The exit code of a test executable that skipped something and failed nothing.
constexpr int kSkipReturnCode = 77;

/// Skips counted in this process (the test executable's main reads it).
inline int& skipped_count() {
  static int n = 0;
  return n;
}

/// LIDARLOC_STRICT=1: a missing dataset, tool or checker fails the test instead of skipping it.
inline bool strict_mode() {
  const char* s = std::getenv("LIDARLOC_STRICT");
  return s && std::strcmp(s, "1") == 0;
}

}  // namespace lidarloc::test

/// Skips the rest of the current test with `message` (streamed), or fails it in strict mode.
#define LIDARLOC_SKIP(message)                                             \
  do {                                                                     \
    if (::lidarloc::test::strict_mode()) {                                 \
      FAIL("not run (LIDARLOC_STRICT=1): " << message);                    \
    }                                                                      \
    ++::lidarloc::test::skipped_count();                                   \
    WARN("SKIPPED: " << message);                                          \
    return;                                                                \
  } while (false)

/// Skips the rest of the current test: a part the build configured out (never a failure).
#define LIDARLOC_SKIP_OPTIONAL(message)       \
  do {                                        \
    ++::lidarloc::test::skipped_count();      \
    WARN("SKIPPED: " << message);             \
    return;                                   \
  } while (false)
