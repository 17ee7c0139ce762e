#pragma once
// The `countershade` command line run as a child process in a fresh folder per test: the exit
// code, stdout and stderr of each run.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace countershade::testing {

class CliProcessTest : public ::testing::Test {
 protected:
  /// prefix names the folder under the temporary directory (with the pid and the test).
  explicit CliProcessTest(std::string prefix) : prefix_(std::move(prefix)) {}

  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("countershade-" + prefix_ + "-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  /// Runs the CLI through the shell with stdout and stderr captured; returns the exit code.
  int run(const std::string& args) {
    const std::string command = std::string(COUNTERSHADE_CLI) + " " + args + " >" +
                                (dir_ / "out").string() + " 2>" + (dir_ / "err").string();
    const int status = std::system(command.c_str());
    out_ = read_text(dir_ / "out");
    err_ = read_text(dir_ / "err");
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  static std::string read_text(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
  }

  std::string path(const char* name) const { return (dir_ / name).string(); }

  std::filesystem::path dir_;
  std::string out_, err_;

 private:
  std::string prefix_;
};

}  // namespace countershade::testing
