#pragma once
// Runs a built command-line tool (from build/bin) in a shell and captures its stdout and exit code,
// for the tests of examples/. Test-only code: uses popen.

#include <cstdio>
#include <string>
#include <sys/wait.h>

#include "support/test_data.hpp"

namespace lidarloc::test {

struct ToolRun {
  int exit_code = -1;
  std::string out;  ///< stdout
};

/// Runs `bin_dir()/tool args` (args are passed to the shell as written; stderr goes to
/// /dev/null unless `keep_stderr`).
inline ToolRun run_tool(const std::string& tool, const std::string& args, bool keep_stderr = false) {
  ToolRun r;
  const std::string cmd = "'" + bin_dir() + "/" + tool + "' " + args + (keep_stderr ? " 2>&1" : " 2>/dev/null");
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int status = pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

inline bool tool_exists(const std::string& tool) { return file_exists(bin_dir() + "/" + tool); }

/// Runs ../shared/tools/check_contract.py TOOL FILE; returns its exit code (0 = conforms), or -1
/// when python3 or the checker is absent (callers skip then).
inline int check_contract(const std::string& tool, const std::string& output_file) {
  const std::string checker = source_dir() + "/../shared/tools/check_contract.py";
  if (!file_exists(checker) || std::system("python3 --version >/dev/null 2>&1") != 0) return -1;
  const int status = std::system(("python3 '" + checker + "' " + tool + " '" + output_file + "' >/dev/null").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -2;
}

}  // namespace lidarloc::test

/// Checks a tool's output file against DESIGN.md §5 with check_contract.py (a failed check is a
/// failed CHECK; without python3 or the checker, a warning says it was skipped).
#define LIDARLOC_CHECK_CONTRACT(tool, output_file)                                               \
  do {                                                                                           \
    const int lidarloc_contract_rc = ::lidarloc::test::check_contract(tool, output_file);      \
    if (lidarloc_contract_rc == -1)                                                             \
      WARN("skipped the contract check: python3 or shared/tools/check_contract.py absent");     \
    else                                                                                         \
      CHECK(lidarloc_contract_rc == 0);                                                          \
  } while (false)

/// Skips the rest of a test (with a warning) when a tool was not built.
#define LIDARLOC_REQUIRE_TOOL(tool)                                                       \
  if (!::lidarloc::test::tool_exists(tool)) {                                            \
    WARN("skipped: tool " << tool << " not built (LIDARLOC_BUILD_EXAMPLES=OFF?)");       \
    return;                                                                              \
  }
