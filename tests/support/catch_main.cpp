// Catch2's main for every test executable: the session's result, or kSkipReturnCode when a test
// skipped something (support/skip.hpp) and none failed — ctest then reports SKIPPED, not passed.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include <cstdio>

#include "support/skip.hpp"

int main(int argc, char* argv[]) {
  const int failed = Catch::Session().run(argc, argv);
  if (failed != 0) return failed == lidarloc::test::kSkipReturnCode ? failed + 1 : failed;
  if (lidarloc::test::skipped_count() > 0) {
    std::fprintf(stderr, "%d test(s) skipped: a dataset, tool or optional part was absent (see the warnings)\n",
                 lidarloc::test::skipped_count());
    return lidarloc::test::kSkipReturnCode;
  }
  return 0;
}
