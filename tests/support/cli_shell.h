#pragma once
// The countershade command line run through the shell, its stdout and stderr captured into
// files of a test's folder (for the tests of one subcommand each; tests/cli/cli_test.cpp
// spawns the process itself to send it signals).

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace countershade::testing {

struct CliOutcome {
  int exit_code = -1;
  std::string out, err;
};

inline std::string read_text_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

/// Runs `countershade ARGS` (cli_path is the binary) with output captured in dir.
inline CliOutcome run_cli_shell(const std::string& cli_path, const std::string& args,
                                const std::filesystem::path& dir) {
  const std::string command =
      cli_path + " " + args + " >" + (dir / "out").string() + " 2>" + (dir / "err").string();
  const int status = std::system(command.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, read_text_file(dir / "out"),
          read_text_file(dir / "err")};
}

}  // namespace countershade::testing
