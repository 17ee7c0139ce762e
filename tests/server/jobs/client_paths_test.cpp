// What a client reads of the server's paths (server/jobs/client_paths.h): a job's input is its
// upload's name, its other files their own names, anything else under the data dir relative to
// it; the data dir is found however it is spelt; text that is no path stays as it is.
#include "server/jobs/client_paths.h"

#include <gtest/gtest.h>

#include "support/test_server.h"

namespace countershade::testing {
namespace {

using server::hide_server_paths;

const std::string kId = "0123456789abcdef0123456789abcdef";

TEST(ClientPaths, AJobsFilesAreNamedAsTheClientKnowsThem) {
  const server::ClientNames names{"/var/lib/countershade", kId, "laurana.ply"};
  EXPECT_EQ(
      hide_server_paths("/var/lib/countershade/jobs/" + kId + "/input.ply: byte 205: bad", names),
      "laurana.ply: byte 205: bad");
  EXPECT_EQ(hide_server_paths("/var/lib/countershade/uploads/" + kId + ".part: short", names),
            "laurana.ply: short");
  EXPECT_EQ(hide_server_paths("cannot write /var/lib/countershade/jobs/" + kId +
                                  "/result.wrl.tmp: No space left on device",
                              names),
            "cannot write result.wrl.tmp: No space left on device");
  EXPECT_EQ(hide_server_paths("/var/lib/countershade/countershade.db: disk I/O error", names),
            "countershade.db: disk I/O error");
  EXPECT_EQ(hide_server_paths("free space of /var/lib/countershade is low", names),
            "free space of the data dir is low");
  EXPECT_EQ(hide_server_paths("line 3: expected 3 values, got 2 (input.ply)", names),
            "line 3: expected 3 values, got 2 (input.ply)");
}

TEST(ClientPaths, TheDataDirIsFoundRelativeAbsoluteAndThroughLinks) {
  const auto root = make_temp_dir("client-paths");
  std::filesystem::create_directories(root / "real");
  std::filesystem::create_directory_symlink(root / "real", root / "link");
  const auto real = std::filesystem::canonical(root / "real").string();
  const server::ClientNames names{root / "link", kId, "scan.obj"};
  EXPECT_EQ(hide_server_paths(real + "/jobs/" + kId + "/input.obj: line 7: bad", names),
            "scan.obj: line 7: bad");
  EXPECT_EQ(hide_server_paths((root / "link").string() + "/jobs/" + kId + "/input.obj", names),
            "scan.obj");
  const auto relative = std::filesystem::relative(root / "link");
  EXPECT_EQ(hide_server_paths(relative.string() + "/jobs/" + kId + "/input.obj: x",
                              {relative, kId, "scan.obj"}),
            "scan.obj: x");
  std::filesystem::remove_all(root);
}

}  // namespace
}  // namespace countershade::testing
