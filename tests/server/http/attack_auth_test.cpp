// Getting in without a token, over real HTTP: every protected route of the route table
// answers 401 to a missing or wrong token (so a route added later is covered as soon as it is
// in the table); the token comparison reads every byte whatever the first mismatch and the
// guess's length; job ids are 128 random bits that cannot be guessed or enumerated, and an
// unknown id and a malformed one get the same 404.
#include <gtest/gtest.h>
#include <sys/mman.h>
#include <unistd.h>

#include <array>
#include <bit>
#include <cmath>
#include <set>

#include "server/http/auth.h"
#include "server/http/router.h"
#include "server/jobs/job_id.h"
#include "support/test_server.h"

namespace countershade::testing {
namespace {

namespace http = boost::beast::http;
using namespace std::chrono_literals;
using server::new_job_id;

const std::string kToken = "auth-attack-token-0123456789abcdef";

class AuthAttacks : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = make_temp_dir("attack-auth"); }
  void TearDown() override {
    server_.reset();
    std::filesystem::remove_all(dir_);
  }
  void start(bool tokens) {
    auto config = test_config(dir_);
    if (tokens) config.tokens = {kToken};
    server_ = std::make_unique<TestServer>(config);
  }
  std::uint16_t port() const { return server_->port(); }

  std::filesystem::path dir_;
  std::unique_ptr<TestServer> server_;
};

nlohmann::json error_of(const HttpResponse& response) {
  return response.json().at("error");
}

std::string with_id(std::string_view pattern, const std::string& id) {
  std::string path(pattern);
  if (const auto brace = path.find("{id}"); brace != std::string::npos) path.replace(brace, 4, id);
  return path;
}

TEST_F(AuthAttacks, EveryProtectedRouteIs401WithoutAValidToken) {
  start(true);
  // Wrong tokens of every kind: none, another of the same length, a prefix, one byte more,
  // the right one under a wrong scheme or without its space, an empty key.
  std::string same_length = kToken;
  same_length.back() ^= 1;
  const std::vector<std::map<std::string, std::string>> attempts = {
      {},
      {{"Authorization", "Bearer " + same_length}},
      {{"Authorization", "Bearer " + kToken.substr(0, kToken.size() - 1)}},
      {{"Authorization", "Bearer " + kToken + "x"}},
      {{"Authorization", "Basic " + kToken}},
      {{"Authorization", "Bearer" + kToken}},
      {{"Authorization", "Bearer "}},
      {{"X-Api-Key", same_length}},
      {{"X-Api-Key", ""}},
      {{"X-Api-Key", std::string(4096, 'k')}},
  };
  const std::string id = new_job_id();
  std::size_t protected_routes = 0;
  for (const auto& route : server::routes()) {
    const std::string method(http::to_string(route.method));
    const auto target = with_id(route.pattern, id);
    SCOPED_TRACE(method + " " + target);
    if (!route.needs_auth) {
      const auto open = http_request(port(), {method, target, {}, ""});
      EXPECT_NE(open.status, 401u) << "a public route asked for a token";
      continue;
    }
    ++protected_routes;
    for (const auto& headers : attempts) {
      HttpRequest request{method, target, headers, ""};
      if (route.kind == server::RouteKind::upload) {
        request.headers["Content-Type"] = "application/octet-stream";
        request.body = sphere_ply(0);
      }
      const auto denied = http_request(port(), request);
      EXPECT_EQ(denied.status, 401u) << (headers.empty() ? "no token" : headers.begin()->second);
      EXPECT_EQ(error_of(denied)["code"], "unauthorized");
      EXPECT_EQ(denied.header("www-authenticate"), "Bearer realm=\"countershade\"");
    }
    // With the token the route is past auth (whatever it then answers for an unknown id).
    HttpRequest allowed{method, target, {{"Authorization", "Bearer " + kToken}}, ""};
    if (route.kind == server::RouteKind::upload) {
      allowed.headers["Content-Type"] = "application/octet-stream";
      allowed.body = sphere_ply(0);
    }
    EXPECT_NE(http_request(port(), allowed).status, 401u);
  }
  EXPECT_GE(protected_routes, 9u);
  // Nothing was created by the refused uploads: one job, from the authorised one.
  const auto list = http_get(port(), "/api/v1/jobs", {{"X-Api-Key", kToken}});
  ASSERT_EQ(list.status, 200u);
  EXPECT_EQ(list.json()["jobs"].size(), 1u);
}

TEST_F(AuthAttacks, TheJobListAndJobsNeedATokenWhenTokensAreOn) {
  start(true);
  const auto created =
      upload_raw(port(), sphere_ply(1), "?params=%7B%22rays%22%3A16%7D", {{"X-Api-Key", kToken}});
  ASSERT_EQ(created.status, 201u);
  const auto id = created.json()["id"].get<std::string>();
  for (const std::string& target :
       std::vector<std::string>{"/api/v1/jobs", "/api/v1/jobs?state=queued", "/api/v1/jobs/" + id,
                                "/api/v1/jobs/" + id + "/report.json"}) {
    SCOPED_TRACE(target);
    const auto denied = http_get(port(), target);
    EXPECT_EQ(denied.status, 401u);
    EXPECT_EQ(denied.body.find(id), std::string::npos) << "a refused answer named the job";
  }
  EXPECT_EQ(http_get(port(), "/api/v1/jobs/" + id, {{"X-Api-Key", kToken}}).status, 200u);
}

/// `size` readable bytes ending exactly at a page that faults when touched.
struct GuardedBuffer {
  GuardedBuffer(std::size_t size) : size(size) {
    page = static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
    base = ::mmap(nullptr, 2 * page, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    ::mprotect(static_cast<char*>(base) + page, page, PROT_NONE);
    data = static_cast<unsigned char*>(base) + page - size;
  }
  ~GuardedBuffer() { ::munmap(base, 2 * page); }
  void* base;
  std::size_t page;
  std::size_t size;
  unsigned char* data;
};

TEST(TokenComparisonDeathTest, ReadsEveryByteWhateverTheFirstMismatch) {
  // The structural check, not a timing one: a comparison that stopped at the first differing
  // byte would never touch the last one. Here the buffer's last byte cannot be read (it lies
  // on a PROT_NONE page, the guarded length being one more than readable), so reading it
  // kills the process: the comparison must die even when byte 0 already differs.
  GuardedBuffer guarded(31);
  std::fill_n(guarded.data, 31, 0xAB);
  unsigned char other[32];
  std::fill_n(other, 32, 0x00);  // differs at byte 0
  ::testing::FLAGS_gtest_death_test_style = "threadsafe";
  EXPECT_DEATH((void)server::constant_time_equal(other, guarded.data, 32), "");
  // Within the readable bytes it answers, and correctly.
  unsigned char same[31];
  std::fill_n(same, 31, 0xAB);
  EXPECT_TRUE(server::constant_time_equal(same, guarded.data, 31));
  same[30] ^= 1;
  EXPECT_FALSE(server::constant_time_equal(same, guarded.data, 31));
  same[30] ^= 1;
  same[0] ^= 0x80;
  EXPECT_FALSE(server::constant_time_equal(same, guarded.data, 31));
}

TEST(TokenComparison, TheGuessLengthDoesNotShortenTheComparison) {
  // Tokens are compared as SHA-256 digests, 32 bytes whatever the guess's length, and every
  // configured token is compared, so neither a guess's length nor which token it is near
  // changes the work done. Here: guesses of every length around the tokens', all refused,
  // and only the exact tokens accepted.
  const std::vector<std::string> tokens = {"first-token-0123456789", "second-token-is-longer-0123"};
  const server::Authenticator auth(tokens);
  for (const auto& token : tokens) {
    EXPECT_TRUE(auth.allows("Bearer " + token, ""));
    EXPECT_TRUE(auth.allows("", token));
    for (std::size_t length = 0; length <= token.size() + 4; ++length) {
      std::string guess = token.substr(0, std::min(length, token.size()));
      guess.resize(length, token.back());
      if (guess == token) continue;
      EXPECT_FALSE(auth.allows("Bearer " + guess, "")) << guess;
      EXPECT_FALSE(auth.allows("", guess)) << guess;
    }
  }
}

TEST(JobIds, Are128RandomBitsNeverSequential) {
  std::set<std::string> seen;
  std::array<int, 128> ones{};
  std::string previous = new_job_id();
  constexpr int kIds = 20000;
  for (int i = 0; i < kIds; ++i) {
    const auto id = new_job_id();
    ASSERT_TRUE(server::is_valid_job_id(id)) << id;
    EXPECT_TRUE(seen.insert(id).second) << "repeated id " << id;
    int differing_bits = 0;
    for (std::size_t k = 0; k < 32; ++k) {
      const int nibble = std::stoi(id.substr(k, 1), nullptr, 16);
      const int before = std::stoi(previous.substr(k, 1), nullptr, 16);
      differing_bits += std::popcount(static_cast<unsigned>(nibble ^ before));
      for (int b = 0; b < 4; ++b) ones[k * 4 + static_cast<std::size_t>(b)] += (nibble >> b) & 1;
    }
    // Consecutive random ids differ in about 64 bits; a counter in about 2.
    EXPECT_GT(differing_bits, 24) << previous << " then " << id;
    previous = id;
  }
  // Every one of the 128 bits is random: each is 1 in about half the ids (a 10-sigma band:
  // a bit stuck or biased by a counter is far outside it, chance is never).
  for (std::size_t bit = 0; bit < 128; ++bit) {
    EXPECT_NEAR(ones[bit], kIds / 2, 10 * std::sqrt(kIds / 4.0)) << "bit " << bit;
  }
}

TEST_F(AuthAttacks, UnknownAndMalformedIdsGetTheSame404) {
  start(false);
  const auto created = upload_raw(port(), sphere_ply(1), "?params=%7B%22rays%22%3A16%7D");
  ASSERT_EQ(created.status, 201u);
  const auto real = created.json()["id"].get<std::string>();
  // The real id with one digit changed, an id of the right form, and malformed ones.
  std::string neighbour = real;
  neighbour.back() = neighbour.back() == '0' ? '1' : '0';
  const std::vector<std::string> ids = {
      neighbour,
      new_job_id(),
      "00000000000000000000000000000001",
      "1",
      real.substr(0, 31),
      real + "0",
      [&] {
        std::string upper = real;
        for (auto& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
        return upper == real ? "G" + real.substr(1) : upper;
      }(),
      "..",
      "%2e%2e",
      "%00",
      "zzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzz",
      "-1",
  };
  const auto keys_of = [](const HttpResponse& response) {
    std::set<std::string> keys;
    const auto error = error_of(response);  // items() would not keep a temporary alive
    for (const auto& [key, value] : error.items()) keys.insert(key);
    return keys;
  };
  std::size_t checked = 0;
  for (const auto& route : server::routes()) {
    // The job routes that take nothing but the id (GET and DELETE).
    if (route.pattern.rfind("/api/v1/jobs/{id}", 0) != 0) continue;
    if (route.method != http::verb::get && route.method != http::verb::delete_) continue;
    const std::string method(http::to_string(route.method));
    const auto unknown =
        http_request(port(), {method, with_id(route.pattern, new_job_id()), {}, ""});
    ASSERT_EQ(unknown.status, 404u) << route.pattern;
    ASSERT_EQ(error_of(unknown)["code"], "not_found");
    for (const auto& id : ids) {
      const auto target = with_id(route.pattern, id);
      SCOPED_TRACE(method + " " + target);
      const auto response = http_request(port(), {method, target, {}, ""});
      // Nothing tells a malformed id from an unknown one: status, code and shape.
      EXPECT_EQ(response.status, 404u);
      ASSERT_NO_THROW(response.json());
      EXPECT_EQ(error_of(response)["code"], "not_found");
      EXPECT_EQ(keys_of(response), keys_of(unknown));
      ++checked;
    }
  }
  EXPECT_GE(checked, 6 * ids.size());
}

}  // namespace
}  // namespace countershade::testing
