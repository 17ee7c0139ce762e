// The web page's static files over real HTTP: content types, cache headers and 304, no way out
// of the www dir however the path is spelled, no token needed for the page itself, and every
// file the page refers to is served.
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <set>

#include "server/http/page_files.h"
#include "support/test_server.h"

namespace countershade::testing {
namespace {

void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

class PageFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = make_temp_dir("page");
    www_ = dir_ / "www";
    std::filesystem::create_directories(www_);
    write_text(www_ / "index.html", "<!doctype html><title>test page</title>");
    write_text(www_ / "app.js", "console.log('app');");
    write_text(www_ / "api.js", "export const api = 1;");
    write_text(www_ / "results.js", "export const results = 1;");
    write_text(www_ / "builds.js", "export const builds = 1;");
    write_text(www_ / "style.css", "body { color: black; }");
    // Beside the www dir, where a traversal would land.
    write_text(dir_ / "secret.txt", "SECRET-BESIDE-WWW");
    write_text(www_ / ".." / "index.html.bak", "SECRET-BACKUP");
  }
  void TearDown() override {
    server_.reset();
    std::filesystem::remove_all(dir_);
  }
  void start(std::filesystem::path www_dir, std::vector<std::string> tokens = {}) {
    auto config = test_config(dir_ / "data");
    config.www_dir = std::move(www_dir);
    config.tokens = std::move(tokens);
    server_ = std::make_unique<TestServer>(std::move(config));
  }
  std::uint16_t port() const { return server_->port(); }

  std::filesystem::path dir_, www_;
  std::unique_ptr<TestServer> server_;
};

TEST_F(PageFiles, ServesEachFileWithItsTypeAndCacheHeaders) {
  start(www_);
  const auto page = http_get(port(), "/");
  ASSERT_EQ(page.status, 200u);
  EXPECT_EQ(page.body, "<!doctype html><title>test page</title>");
  EXPECT_EQ(page.header("content-type"), "text/html; charset=utf-8");
  EXPECT_EQ(page.header("cache-control"), "no-cache");
  EXPECT_EQ(page.header("x-content-type-options"), "nosniff");
  EXPECT_NE(page.header("content-security-policy").find("default-src 'self'"), std::string::npos);
  EXPECT_FALSE(page.header("etag").empty());

  const std::vector<std::pair<std::string, std::string>> assets = {
      {"/app.js", "text/javascript; charset=utf-8"},
      {"/api.js", "text/javascript; charset=utf-8"},
      {"/results.js", "text/javascript; charset=utf-8"},
      {"/builds.js", "text/javascript; charset=utf-8"},
      {"/style.css", "text/css; charset=utf-8"}};
  for (const auto& [path, type] : assets) {
    const auto response = http_get(port(), path);
    EXPECT_EQ(response.status, 200u) << path;
    EXPECT_EQ(response.header("content-type"), type) << path;
    EXPECT_EQ(response.header("cache-control"), "no-cache") << path;
  }
  EXPECT_EQ(http_get(port(), "/style.css").body, "body { color: black; }");
}

TEST_F(PageFiles, AnUnchangedFileIsNotModifiedAndAnEditIsServedAtOnce) {
  start(www_);
  const auto first = http_get(port(), "/app.js");
  const auto etag = first.header("etag");
  ASSERT_FALSE(etag.empty());
  const auto again = http_get(port(), "/app.js", {{"If-None-Match", etag}});
  EXPECT_EQ(again.status, 304u);
  EXPECT_TRUE(again.body.empty());
  EXPECT_EQ(again.header("etag"), etag);

  write_text(www_ / "app.js", "console.log('a new version, longer than before');");
  const auto edited = http_get(port(), "/app.js", {{"If-None-Match", etag}});
  EXPECT_EQ(edited.status, 200u);
  EXPECT_EQ(edited.body, "console.log('a new version, longer than before');");
  EXPECT_NE(edited.header("etag"), etag);
}

TEST_F(PageFiles, NoPathReachesOutsideTheWwwDir) {
  start(www_);
  const std::vector<std::string> targets = {"/../secret.txt",
                                            "/%2e%2e/secret.txt",
                                            "/%2E%2E%2Fsecret.txt",
                                            "/..%2fsecret.txt",
                                            "/app.js/../../secret.txt",
                                            "/%2e%2e%2f%2e%2e%2fetc%2fpasswd",
                                            "/app.js%00.png",
                                            "/index.html%00",
                                            "//secret.txt",
                                            "/index.html",
                                            "/index.html.bak",
                                            "/./app.js",
                                            "/www/../secret.txt",
                                            "/%2fetc%2fpasswd",
                                            "/app.js?../../secret.txt",
                                            "/style.css%2f..%2f..%2fsecret.txt"};
  for (const auto& target : targets) {
    const auto response = http_get(port(), target);
    EXPECT_EQ(response.body.find("SECRET"), std::string::npos) << target;
    EXPECT_EQ(response.body.find("root:"), std::string::npos) << target;
    if (target == "/app.js?../../secret.txt") {
      EXPECT_EQ(response.status, 200u) << "a query does not name a file";
      EXPECT_EQ(response.body, "console.log('app');");
    } else {
      EXPECT_TRUE(response.status == 404u || response.status == 400u)
          << target << " answered " << response.status;
    }
  }
  // A raw NUL byte in the request line.
  const auto raw =
      raw_exchange(port(), std::string("GET /app.js\0/../secret.txt HTTP/1.1\r\n", 38) +
                               "Host: x\r\nConnection: close\r\n\r\n");
  if (raw) {
    EXPECT_EQ(raw->status, 400u);
    EXPECT_EQ(raw->body.find("SECRET"), std::string::npos);
  }
}

TEST_F(PageFiles, ThePageNeedsNoTokenButTheApiDoes) {
  start(www_, {"page-test-token-0123456789"});
  EXPECT_EQ(http_get(port(), "/").status, 200u);
  EXPECT_EQ(http_get(port(), "/app.js").status, 200u);
  EXPECT_EQ(http_get(port(), "/api/v1/jobs").status, 401u);
}

TEST_F(PageFiles, AMissingFileIsA404ThatSaysWhere) {
  start(dir_ / "no-such-dir");
  const auto response = http_get(port(), "/");
  EXPECT_EQ(response.status, 404u);
  EXPECT_NE(response.json()["error"]["message"].get<std::string>().find("index.html is missing"),
            std::string::npos);
}

// Without www_dir the server finds the repository's page (a build tree) and serves every file
// the page names: a new asset without its route fails here.
TEST_F(PageFiles, TheDefaultDirHoldsThePageAndEverythingItLoads) {
  const auto source = server::default_www_dir();
  ASSERT_FALSE(source.empty()) << "the source tree's server/www was not found";
  start({});
  const auto page = http_get(port(), "/");
  ASSERT_EQ(page.status, 200u);
  EXPECT_EQ(page.body, read_file(source / "index.html"));

  std::set<std::string> referenced;
  const std::regex html_ref(R"re((?:src|href)="(/[^"]*)")re");
  for (std::sregex_iterator it(page.body.begin(), page.body.end(), html_ref), end; it != end; ++it)
    referenced.insert((*it)[1]);
  const std::regex js_import(R"re(from "\./([a-z_]+\.js)")re");
  for (const auto& entry : std::filesystem::directory_iterator(source)) {
    if (entry.path().extension() != ".js") continue;
    const auto text = read_file(entry.path());
    for (std::sregex_iterator it(text.begin(), text.end(), js_import), end; it != end; ++it)
      referenced.insert("/" + (*it)[1].str());
  }
  EXPECT_TRUE(referenced.contains("/app.js"));
  EXPECT_TRUE(referenced.contains("/api.js"));
  for (const auto& path : referenced) {
    const auto response = http_get(port(), path);
    EXPECT_EQ(response.status, 200u) << path;
    EXPECT_EQ(response.body, read_file(source / path.substr(1))) << path;
  }
}

}  // namespace
}  // namespace countershade::testing
