// `countershade printers` and `countershade print` as processes: output, exit codes, and a print
// that lands in a hot folder through the spool.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "support/test_dirs.h"

namespace fs = std::filesystem;

namespace {

struct Run {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

Run run(const std::string& arguments) {
  const std::string command = std::string(COUNTERSHADE_CLI) + " " + arguments + " 2>&1";
  Run result;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return result;
  std::array<char, 4096> buffer;
  while (const std::size_t n = std::fread(buffer.data(), 1, buffer.size(), pipe)) {
    result.output.append(buffer.data(), n);
  }
  const int status = ::pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

class PrintCliTest : public countershade::testing::TempDirTest {
 protected:
  void SetUp() override {
    TempDirTest::SetUp();
    fs::create_directories(dir_ / "in");
    printer_ = "--printer lab=hotfolder:" + (dir_ / "in").string();
    db_ = "--spool-db " + (dir_ / "spool.db").string();
  }
  std::string printer_, db_;
};

TEST_F(PrintCliTest, PrintersListsConfiguredAndUsb) {
  std::ofstream(dir_ / "config.json")
      << R"({"printers": [{"name": "usb-z450", "uri": "usb://1a2b:0450?serial=S1"}]})";
  const auto r = run("printers --config " + (dir_ / "config.json").string() + " " + printer_);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("lab "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("ready"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("usb-z450"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("USB printer-class devices:"), std::string::npos) << r.output;
  const auto j = run("printers --json " + printer_);
  ASSERT_EQ(j.exit_code, 0) << j.output;
  const auto parsed = nlohmann::json::parse(j.output);
  EXPECT_EQ(parsed["printers"][0]["name"], "lab");
  EXPECT_TRUE(parsed["usb_devices"].is_array());
}

TEST_F(PrintCliTest, PrintDeliversToTheHotFolder) {
  std::ofstream(dir_ / "bunny.wrl") << "#VRML V2.0 utf8\n";
  // The ticket is made from a whole report, as enhance writes it: 30 mm at 0.102 mm layers.
  std::ofstream(dir_ / "part.off")
      << "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
  const auto enhanced =
      run("enhance " + (dir_ / "part.off").string() + " -o " + (dir_ / "part.wrl").string() +
          " --height-mm 30 --rays 16 --quiet" + " --report " + (dir_ / "report.json").string());
  ASSERT_EQ(enhanced.exit_code, 0) << enhanced.output;
  const auto r = run("print " + (dir_ / "bunny.wrl").string() + " " + printer_ + " " + db_ +
                     " --report " + (dir_ / "report.json").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("completed after 1 attempt"), std::string::npos) << r.output;
  std::ifstream ticket(dir_ / "in" / "bunny.1.json");
  ASSERT_TRUE(ticket) << r.output;
  const auto t = nlohmann::json::parse(ticket);
  EXPECT_EQ(t["layers"], 295);
  EXPECT_EQ(t["part_name"], "bunny");
  EXPECT_TRUE(fs::exists(dir_ / "in" / "bunny.1.wrl"));
}

TEST_F(PrintCliTest, ExitCodes) {
  std::ofstream(dir_ / "part.wrl") << "#VRML V2.0 utf8\n";
  const std::string part = (dir_ / "part.wrl").string();
  EXPECT_EQ(run("print " + part + " " + db_).exit_code, 2);                       // no printer
  EXPECT_EQ(run("print " + part + " --printer lab=ftp:/x " + db_).exit_code, 2);  // bad URI
  EXPECT_EQ(run("print " + part + " " + printer_ + " --printer other " + db_).exit_code, 2);
  EXPECT_EQ(run("print " + (dir_ / "none.wrl").string() + " " + printer_ + " " + db_).exit_code, 3);
  std::ofstream(dir_ / "broken.json") << "{";
  EXPECT_EQ(run("printers --config " + (dir_ / "broken.json").string()).exit_code, 3);
  EXPECT_EQ(run("printers --config " + (dir_ / "absent.json").string()).exit_code, 3);
  // A printer that never becomes reachable: the entry stays queued, exit 1.
  const auto offline = run("print " + part + " --printer z=usb://1a2b:0450 --timeout 1 " + db_);
  EXPECT_EQ(offline.exit_code, 1) << offline.output;
  EXPECT_NE(offline.output.find("stays in the spool"), std::string::npos) << offline.output;
}

}  // namespace
