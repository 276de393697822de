#pragma once
// The check() of the test mains that run without Catch2 (no_exceptions_main.cpp,
// umbrella_main.cpp): prints each failed check and counts it; main returns
// plain_check_exit(name), non-zero when any check failed (failing the ctest).
#include <cstdio>

namespace lidarloc_test {
inline int& plain_check_failures() {
  static int failures = 0;
  return failures;
}
inline void check(bool ok, const char* what) {
  if (!ok) {
    std::printf("FAILED: %s\n", what);
    ++plain_check_failures();
  }
}
inline int plain_check_exit(const char* name) {
  const int failures = plain_check_failures();
  std::printf("%s: %s\n", name, failures == 0 ? "all checks passed" : "checks FAILED");
  return failures == 0 ? 0 : 1;
}
/// A user's point struct: x, y, z and an intensity, all float.
struct PointXYZI {
  float x, y, z, intensity;
};
}  // namespace lidarloc_test
