// Hostile clients at the HTTP layer, each over a raw loopback socket against the real server,
// with the answer expected: oversized and too many headers (431, closed), slowloris (closed
// after the header timeout), idle keep-alive connections (closed after the idle timeout, or
// oldest first for a new client at max_connections), a flood of idle connections (normal
// requests still served; past max_connections 503 when none is an idle keep-alive one), and
// request smuggling (bytes after a body are a new request that must authenticate itself;
// ambiguous lengths are 400).
#include <gtest/gtest.h>

#include <fstream>
#include <future>
#include <memory>
#include <thread>

#include "support/raw_connection.h"
#include "support/test_server.h"

namespace countershade::testing {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

const std::string kToken = "attack-test-token-0123456789";

class ConnectionAttacks : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = make_temp_dir("attack-conn"); }
  void TearDown() override {
    server_.reset();
    std::filesystem::remove_all(dir_);
  }
  server::ServerConfig config() const {
    auto config = test_config(dir_);
    config.header_timeout = 1s;
    config.idle_timeout = 1s;
    return config;
  }
  void start(server::ServerConfig config) {
    server_ = std::make_unique<TestServer>(std::move(config));
  }
  std::uint16_t port() const { return server_->port(); }

  /// Waits (5 s at most) until the server counts `open` connections, `idle` of them listed as
  /// idle between requests. What a client sees comes before the server's own view: an answer
  /// is read before the server's write handler lists the connection as idle, and a client's
  /// close is noticed only when the server's read completes.
  ::testing::AssertionResult settles_at(std::size_t open, std::size_t idle) {
    const auto deadline = Clock::now() + 5s;
    while (server_->open_connections() != open || server_->idle_connections() != idle) {
      if (Clock::now() > deadline) {
        return ::testing::AssertionFailure()
               << server_->open_connections() << " open and " << server_->idle_connections()
               << " idle, not " << open << " and " << idle;
      }
      std::this_thread::sleep_for(1ms);
    }
    return ::testing::AssertionSuccess();
  }

  /// The server still answers a normal request.
  void expect_healthy() {
    const auto response = http_get(port(), "/healthz");
    EXPECT_EQ(response.status, 200u);
  }

  std::filesystem::path dir_;
  std::unique_ptr<TestServer> server_;
};

std::string error_code(const HttpResponse& response) {
  return response.json().at("error").at("code").get<std::string>();
}

/// Sends `bytes` from another thread (the server may stop reading part-way) while this one
/// reads until the server closes; returns the responses and whether it closed in time.
std::pair<std::vector<HttpResponse>, bool> exchange(std::uint16_t port, std::string bytes,
                                                    std::chrono::milliseconds timeout = 10s) {
  RawConnection connection(port);
  auto sender = std::async(std::launch::async,
                           [&connection, bytes = std::move(bytes)] { connection.send(bytes); });
  const auto received = connection.read_until_closed(timeout);
  sender.wait();
  return {parse_responses(received.bytes), received.closed};
}

TEST_F(ConnectionAttacks, OneHugeHeaderIs431AndTheConnectionCloses) {
  start(config());
  const std::string request =
      "GET /healthz HTTP/1.1\r\nHost: x\r\nX-Big: " + std::string(1024 * 1024, 'a') + "\r\n\r\n";
  const auto [responses, closed] = exchange(port(), request);
  ASSERT_EQ(responses.size(), 1u);
  EXPECT_EQ(responses[0].status, 431u);
  EXPECT_EQ(error_code(responses[0]), "header_too_large");
  EXPECT_TRUE(closed);
  expect_healthy();
}

TEST_F(ConnectionAttacks, AHugeRequestLineIs431AndTheConnectionCloses) {
  start(config());
  const std::string request =
      "GET /healthz?" + std::string(100 * 1024, 'q') + " HTTP/1.1\r\nHost: x\r\n\r\n";
  const auto [responses, closed] = exchange(port(), request);
  ASSERT_EQ(responses.size(), 1u);
  EXPECT_EQ(responses[0].status, 431u);
  EXPECT_TRUE(closed);
  expect_healthy();
}

TEST_F(ConnectionAttacks, ThousandsOfHeaderFieldsAre431) {
  start(config());
  // Small fields: 1000 of them fit the byte limit, so the field count must refuse them.
  std::string request = "GET /healthz HTTP/1.1\r\nHost: x\r\n";
  for (int i = 0; i < 1000; ++i) request += "a: b\r\n";
  request += "\r\n";
  ASSERT_LT(request.size(), server_->config().header_limit_bytes);
  auto [responses, closed] = exchange(port(), request);
  ASSERT_EQ(responses.size(), 1u);
  EXPECT_EQ(responses[0].status, 431u);
  EXPECT_EQ(error_code(responses[0]), "too_many_header_fields");
  EXPECT_TRUE(closed);
  // 10000 fields are over the byte limit as well: 431 either way.
  request = "GET /healthz HTTP/1.1\r\nHost: x\r\n";
  for (int i = 0; i < 10000; ++i) request += "X-" + std::to_string(i) + ": b\r\n";
  request += "\r\n";
  std::tie(responses, closed) = exchange(port(), request);
  ASSERT_EQ(responses.size(), 1u);
  EXPECT_EQ(responses[0].status, 431u);
  EXPECT_TRUE(closed);
  // The limit itself: 100 fields pass.
  request = "GET /healthz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n";
  for (int i = 0; i < 98; ++i) request += "a: b\r\n";
  std::tie(responses, closed) = exchange(port(), request + "\r\n");
  ASSERT_EQ(responses.size(), 1u);
  EXPECT_EQ(responses[0].status, 200u);
}

TEST_F(ConnectionAttacks, SlowlorisIsClosedAfterTheHeaderTimeout) {
  start(config());  // header_timeout 1 s
  RawConnection connection(port());
  const auto t0 = Clock::now();
  ASSERT_TRUE(connection.send("GET /healthz HTTP/1.1\r\nHost: x\r\n"));
  // One byte every 100 ms, each well inside any per-read timeout: 8 s of header if allowed.
  bool closed = false;
  for (int i = 0; i < 80 && !closed; ++i) {
    std::this_thread::sleep_for(100ms);
    closed = !connection.send("X") || connection.peer_closed();
  }
  const auto elapsed = Clock::now() - t0;
  EXPECT_TRUE(closed) << "the trickled header was still being read after 8 s";
  EXPECT_GE(elapsed, 900ms);
  EXPECT_LT(elapsed, 3s);
  EXPECT_TRUE(connection.read_until_closed(1s).bytes.find("200 OK") == std::string::npos);
  expect_healthy();
}

TEST_F(ConnectionAttacks, TrickledSecondRequestOnAKeepAliveConnectionIsCutToo) {
  start(config());
  RawConnection connection(port());
  ASSERT_TRUE(connection.send("GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n"));
  ASSERT_EQ(connection.read_responses(1, 5s).size(), 1u);
  // The idle clock stops at the first byte; from there the header has header_timeout.
  const auto t0 = Clock::now();
  bool closed = false;
  for (int i = 0; i < 80 && !closed; ++i) {
    closed = !connection.send("G") || connection.peer_closed();
    std::this_thread::sleep_for(100ms);
  }
  EXPECT_TRUE(closed);
  EXPECT_LT(Clock::now() - t0, 3s);
}

TEST_F(ConnectionAttacks, IdleConnectionsAreClosedAfterTheirTimeouts) {
  start(config());
  // Never sends a byte: closed after the header timeout (1 s).
  RawConnection silent(port());
  auto t0 = Clock::now();
  EXPECT_TRUE(silent.read_until_closed(5s).closed);
  EXPECT_GE(Clock::now() - t0, 900ms);
  EXPECT_LT(Clock::now() - t0, 3s);
  // Keep-alive after a request: closed after the idle timeout (1 s), the answer intact.
  RawConnection keep_alive(port());
  ASSERT_TRUE(keep_alive.send("GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n"));
  t0 = Clock::now();
  const auto received = keep_alive.read_until_closed(5s);
  EXPECT_TRUE(received.closed);
  EXPECT_GE(Clock::now() - t0, 900ms);
  EXPECT_LT(Clock::now() - t0, 3s);
  const auto responses = parse_responses(received.bytes);
  ASSERT_EQ(responses.size(), 1u);
  EXPECT_EQ(responses[0].status, 200u);
}

TEST_F(ConnectionAttacks, ManyIdleConnectionsDoNotStopANormalRequest) {
  start(config());
  std::vector<std::unique_ptr<RawConnection>> idle;
  for (int i = 0; i < 150; ++i) idle.push_back(std::make_unique<RawConnection>(port()));
  for (int i = 0; i < 50; ++i) {
    idle.push_back(std::make_unique<RawConnection>(port()));
    idle.back()->send("GET /healthz HTTP/1.1\r\nX: ");  // header started, never finished
  }
  const auto t0 = Clock::now();
  expect_healthy();
  EXPECT_LT(Clock::now() - t0, 1s);
}

TEST_F(ConnectionAttacks, PastMaxConnectionsIs503UntilIdleOnesTimeOut) {
  auto limited = config();
  limited.max_connections = 16;
  start(limited);
  std::vector<std::unique_ptr<RawConnection>> idle;
  for (int i = 0; i < 16; ++i) idle.push_back(std::make_unique<RawConnection>(port()));
  std::this_thread::sleep_for(200ms);  // all accepted
  const auto refused = exchange(port(), "GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n");
  ASSERT_EQ(refused.first.size(), 1u);
  EXPECT_EQ(refused.first[0].status, 503u);
  EXPECT_EQ(error_code(refused.first[0]), "too_many_connections");
  EXPECT_EQ(refused.first[0].header("retry-after"), "7");
  EXPECT_TRUE(refused.second);
  // The idle ones hit the header timeout and free their slots.
  for (auto& connection : idle) EXPECT_TRUE(connection->read_until_closed(5s).closed);
  std::this_thread::sleep_for(100ms);
  expect_healthy();
}

TEST_F(ConnectionAttacks, AtTheLimitTheOldestIdleKeepAliveConnectionMakesRoom) {
  auto limited = config();
  limited.max_connections = 4;
  limited.idle_timeout = 30s;  // none would close on its own during the test
  limited.header_timeout = 30s;
  start(limited);
  // Four keep-alive connections, each idle after one answered request, the first the oldest.
  std::vector<std::unique_ptr<RawConnection>> kept;
  for (int i = 0; i < 4; ++i) {
    kept.push_back(std::make_unique<RawConnection>(port()));
    ASSERT_TRUE(kept.back()->send("GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n"));
    ASSERT_EQ(kept.back()->read_responses(1, 5s).size(), 1u);
  }
  ASSERT_TRUE(settles_at(4, 4));
  // A new client is served, not refused; the connection idle longest was closed for it.
  const auto t0 = Clock::now();
  expect_healthy();
  EXPECT_TRUE(kept[0]->read_until_closed(5s).closed);
  EXPECT_LT(Clock::now() - t0, 2s);
  for (std::size_t i = 1; i < kept.size(); ++i) EXPECT_FALSE(kept[i]->peer_closed()) << i;
  // Until the server has let go of the closed one and of the new client's connection (which
  // that client closed, idle), it is still at its limit.
  ASSERT_TRUE(settles_at(3, 3));
  // A kept connection still works, and is idle anew (its first answer is still among those it
  // has read: the second is the new one). With the limit reached again, the next new client
  // takes the place of the one idle longest now: the third.
  ASSERT_TRUE(kept[1]->send("GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n"));
  ASSERT_EQ(kept[1]->read_responses(2, 5s).size(), 2u);
  kept.push_back(std::make_unique<RawConnection>(port()));
  ASSERT_TRUE(kept.back()->send("GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n"));
  ASSERT_EQ(kept.back()->read_responses(1, 5s).size(), 1u);
  ASSERT_TRUE(settles_at(4, 4));
  expect_healthy();
  EXPECT_TRUE(kept[2]->read_until_closed(5s).closed);
  for (const std::size_t i : {1u, 3u, 4u}) EXPECT_FALSE(kept[i]->peer_closed()) << i;

  // Connections in the middle of a request are never closed for another: with every slot busy
  // a new client is refused.
  kept.clear();
  ASSERT_TRUE(settles_at(0, 0));  // their slots are free again
  std::vector<std::unique_ptr<RawConnection>> busy;
  for (int i = 0; i < 4; ++i) {
    busy.push_back(std::make_unique<RawConnection>(port()));
    busy.back()->send("GET /healthz HTTP/1.1\r\nX: ");  // a header begun, never finished
  }
  ASSERT_TRUE(settles_at(4, 0));  // all four accepted
  const auto refused = exchange(port(), "GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n");
  ASSERT_EQ(refused.first.size(), 1u);
  EXPECT_EQ(refused.first[0].status, 503u);
  for (const auto& connection : busy) EXPECT_FALSE(connection->peer_closed());
}

TEST_F(ConnectionAttacks, BytesAfterTheBodyAreANewRequestThatMustAuthenticate) {
  auto with_tokens = config();
  with_tokens.tokens = {kToken};
  start(with_tokens);
  // An authorised request whose body holds a request (just body bytes), followed by more
  // bytes than Content-Length: those are parsed as the next request, which has no token.
  const std::string inner = "GET /api/v1/jobs HTTP/1.1\r\nHost: x\r\n\r\n";
  const std::string smuggled = "GET /metrics HTTP/1.1\r\nHost: x\r\n\r\n";
  const std::string request = "GET /api/v1/jobs HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " +
                              kToken + "\r\nContent-Length: " + std::to_string(inner.size()) +
                              "\r\n\r\n" + inner + smuggled;
  RawConnection connection(port());
  ASSERT_TRUE(connection.send(request));
  const auto responses = connection.read_responses(2, 5s);
  ASSERT_EQ(responses.size(), 2u);
  EXPECT_EQ(responses[0].status, 200u);
  EXPECT_EQ(responses[1].status, 401u);
  EXPECT_EQ(error_code(responses[1]), "unauthorized");
}

TEST_F(ConnectionAttacks, BytesAfterAnUploadAreANewRequestThatMustAuthenticate) {
  auto with_tokens = config();
  with_tokens.tokens = {kToken};
  start(with_tokens);
  const auto mesh = sphere_ply(1);
  const std::string smuggled =
      "DELETE /api/v1/jobs/0123456789abcdef0123456789abcdef HTTP/1.1\r\n"
      "Host: x\r\n\r\n";
  const std::string head =
      "POST /api/v1/jobs?params=%7B%22rays%22%3A16%7D HTTP/1.1\r\nHost: x\r\n"
      "X-Api-Key: " +
      kToken + "\r\nContent-Type: application/octet-stream\r\n";
  for (const bool chunked : {false, true}) {
    SCOPED_TRACE(chunked ? "chunked" : "Content-Length");
    std::string request = head;
    if (chunked) {
      char size[32];
      std::snprintf(size, sizeof size, "%zx", mesh.size());
      request += "Transfer-Encoding: chunked\r\n\r\n" + std::string(size) + "\r\n" + mesh +
                 "\r\n0\r\n\r\n" + smuggled;
    } else {
      request += "Content-Length: " + std::to_string(mesh.size()) + "\r\n\r\n" + mesh + smuggled;
    }
    RawConnection connection(port());
    ASSERT_TRUE(connection.send(request));
    const auto responses = connection.read_responses(2, 10s);
    ASSERT_EQ(responses.size(), 2u);
    EXPECT_EQ(responses[0].status, 201u) << responses[0].body;
    EXPECT_EQ(responses[1].status, 401u);
  }
}

TEST_F(ConnectionAttacks, AmbiguousBodyLengthsAre400AndClose) {
  start(config());
  const std::string start =
      "POST /api/v1/jobs HTTP/1.1\r\nHost: x\r\n"
      "Content-Type: application/octet-stream\r\n";
  const std::string body = "5\r\nhello\r\n0\r\n\r\n";
  const std::vector<std::string> headers = {
      "Content-Length: 15\r\nTransfer-Encoding: chunked\r\n",
      "Transfer-Encoding: chunked\r\nContent-Length: 15\r\n",
      "Transfer-Encoding: gzip\r\n",                   // not chunked: length unknown
      "Transfer-Encoding: chunked, gzip\r\n",          // chunked not last
      "Content-Length: 15\r\nContent-Length: 16\r\n",  // two different lengths
      "Content-Length: -15\r\n",
  };
  for (const auto& header : headers) {
    SCOPED_TRACE(header);
    const auto [responses, closed] =
        exchange(port(), start + header + "\r\n" + body + "GET /healthz HTTP/1.1\r\n\r\n");
    ASSERT_EQ(responses.size(), 1u) << "the bytes after the body must not be answered";
    EXPECT_EQ(responses[0].status, 400u);
    EXPECT_TRUE(closed);
  }
  // The same on a plain route.
  const auto [responses, closed] =
      exchange(port(),
               "GET /healthz HTTP/1.1\r\nHost: x\r\nContent-Length: 5\r\n"
               "Transfer-Encoding: chunked\r\n\r\n" +
                   body);
  ASSERT_EQ(responses.size(), 1u);
  EXPECT_EQ(responses[0].status, 400u);
  EXPECT_TRUE(closed);
  expect_healthy();
}

// The header timeout bounds each piece of a response, not the whole of it: a large result
// reaches a client slower than the timeout allows for the whole file (a museum's Wi-Fi),
// while a client that stops reading altogether is still cut off. A 12 MB page file stands
// in for a large result; the client's small receive window keeps the kernel from buffering
// most of it.
class SlowReaders : public ConnectionAttacks {
 protected:
  static constexpr std::size_t kFileBytes = 12 * 1024 * 1024;
  void SetUp() override {
    ConnectionAttacks::SetUp();
    const auto www = dir_ / "www";
    std::filesystem::create_directories(www);
    std::ofstream(www / "app.js", std::ios::binary) << std::string(kFileBytes, 'x');
    auto config = this->config();
    config.www_dir = www;
    start(std::move(config));
  }
  static constexpr std::string_view kRequest =
      "GET /app.js HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n";
};

TEST_F(SlowReaders, ALargeResponseReachesAClientSlowerThanTheTimeout) {
  RawConnection connection(port(), 32 * 1024);
  ASSERT_TRUE(connection.send(kRequest));
  const auto started = Clock::now();
  const auto received = connection.read_paced(4 * 1024 * 1024, 30s);  // about 3 s in all
  EXPECT_GT(Clock::now() - started, 2s) << "the client did not read slowly";
  const auto responses = parse_responses(received.bytes);
  ASSERT_EQ(responses.size(), 1u) << received.bytes.size() << " bytes arrived";
  EXPECT_EQ(responses[0].status, 200u);
  EXPECT_EQ(responses[0].body.size(), kFileBytes);
}

TEST_F(SlowReaders, AClientThatStopsReadingIsCutOff) {
  RawConnection connection(port(), 32 * 1024);
  ASSERT_TRUE(connection.send(kRequest));
  std::this_thread::sleep_for(3s);  // three header timeouts without reading a byte
  const auto received = connection.read_until_closed(10s);
  EXPECT_TRUE(received.closed);
  EXPECT_LT(received.bytes.size(), kFileBytes) << "the whole file was buffered: test is void";
  expect_healthy();
}

}  // namespace
}  // namespace countershade::testing
