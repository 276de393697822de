#pragma once
// Runs a built command-line tool (from build/bin) in a shell and captures its stdout and exit code,
// for the tests of examples/. Test-only code: uses popen.

#include <cstdio>
#include <string>
#include <sys/wait.h>

#include "support/temp_dir.hpp"
#include "support/test_data.hpp"
#include "support/text_files.hpp"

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

/// The Python interpreter for the project's scripts: Debian's /usr/bin/python3 when present (the
/// first python3 on PATH may be another interpreter), else python3 from PATH; empty when neither runs.
inline std::string python3() {
  if (std::system("/usr/bin/python3 --version >/dev/null 2>&1") == 0) return "/usr/bin/python3";
  if (std::system("python3 --version >/dev/null 2>&1") == 0) return "python3";
  return {};
}

/// Runs scripts/check_contract.py TOOL FILE (the tools' output contracts, docs/tools.md); returns
/// its exit code (0 = conforms), or -1 when no Python interpreter is available.
inline int check_contract(const std::string& tool, const std::string& output_file) {
  static const std::string py = python3();
  const std::string checker = source_dir() + "/scripts/check_contract.py";
  if (py.empty() || !file_exists(checker)) return -1;
  const int status = std::system((py + " '" + checker + "' " + tool + " '" + output_file + "' >/dev/null").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -2;
}

}  // namespace lidarloc::test

/// Checks a tool's output file with scripts/check_contract.py (a failed check is a failed CHECK).
/// Without a Python interpreter the check is counted as skipped (a failure under LIDARLOC_STRICT=1)
/// and the test goes on.
#define LIDARLOC_CHECK_CONTRACT(tool, output_file)                                         \
  do {                                                                                     \
    const int lidarloc_contract_rc = ::lidarloc::test::check_contract(tool, output_file); \
    if (lidarloc_contract_rc == -1) {                                                      \
      if (::lidarloc::test::strict_mode()) FAIL("contract check not run: no python3");     \
      ++::lidarloc::test::skipped_count();                                                 \
      WARN("SKIPPED: the contract check of " << tool << " (no python3)");                   \
    } else {                                                                               \
      INFO("scripts/check_contract.py " << tool << " " << output_file);                    \
      CHECK(lidarloc_contract_rc == 0);                                                    \
    }                                                                                      \
  } while (false)

/// LIDARLOC_CHECK_CONTRACT on output held in a string (written to a scratch file first).
#define LIDARLOC_CHECK_CONTRACT_TEXT(tool, output_text)                                                   \
  do {                                                                                                    \
    const std::string lidarloc_contract_file = ::lidarloc::test::scratch_dir().file(std::string(tool) + "_contract.out"); \
    ::lidarloc::test::write_text(lidarloc_contract_file, output_text);                                   \
    LIDARLOC_CHECK_CONTRACT(tool, lidarloc_contract_file);                                               \
  } while (false)

/// Skips the rest of a test when a tool was not built.
#define LIDARLOC_REQUIRE_TOOL(tool)             \
  if (!::lidarloc::test::tool_exists(tool))     \
  LIDARLOC_SKIP("tool " << tool << " not built in " << ::lidarloc::test::bin_dir())
