// The HTTP pieces without a network: multipart streaming, targets, config, auth, ids, the
// order of idle connections.
#include <gtest/gtest.h>

#include "api/job.h"
#include "api/job_event.h"
#include "server/config.h"
#include "server/http/auth.h"
#include "server/http/idle_connections.h"
#include "server/http/multipart_parser.h"
#include "server/http/upload_receiver.h"
#include "server/http/url.h"
#include "server/jobs/job_id.h"
#include "support/http_client.h"

namespace countershade::server {
namespace {

struct Collected {
  std::vector<PartHeaders> parts;
  std::vector<std::string> data;
};

Collected parse_in_chunks(const std::string& boundary, const std::string& body, std::size_t chunk) {
  Collected out;
  MultipartParser parser(boundary, {
                                       [&](const PartHeaders& h) {
                                         out.parts.push_back(h);
                                         out.data.emplace_back();
                                       },
                                       [&](std::string_view d) { out.data.back().append(d); },
                                       [] {},
                                   });
  for (std::size_t i = 0; i < body.size(); i += chunk) parser.feed(body.substr(i, chunk));
  parser.finish();
  return out;
}

TEST(Multipart, EveryChunkSizeGivesTheSameParts) {
  // File content with partial delimiters and CRLFs (a boundary never occurs whole in content),
  // so a split in any place matters.
  const std::string file = "ply--XYZ\r\n-\r\n--XY\r\n--X" + std::string(300, '\0') + "end\r\n";
  const auto body = testing::multipart_body(
      "XYZ", {{"params", "", R"({"rays": 32})"}, {"file", "bunny.ply", file}});
  for (std::size_t chunk : {1u, 2u, 3u, 7u, 64u, 100000u}) {
    const auto got = parse_in_chunks("XYZ", body, chunk);
    ASSERT_EQ(got.parts.size(), 2u) << "chunk " << chunk;
    EXPECT_EQ(got.parts[0].name, "params");
    EXPECT_EQ(got.data[0], R"({"rays": 32})");
    EXPECT_EQ(got.parts[1].name, "file");
    EXPECT_EQ(got.parts[1].filename.value_or(""), "bunny.ply");
    EXPECT_EQ(got.data[1], file) << "chunk " << chunk;
  }
}

TEST(Multipart, TruncatedBodyIsAnError) {
  const auto body = testing::multipart_body("b", {{"file", "a.ply", "data"}});
  MultipartParser parser("b", {[](const PartHeaders&) {}, [](std::string_view) {}, [] {}});
  parser.feed(body.substr(0, body.size() - 8));
  EXPECT_THROW(parser.finish(), MultipartError);
}

TEST(Multipart, BoundaryFromContentType) {
  EXPECT_EQ(multipart_boundary("multipart/form-data; boundary=abc").value_or(""), "abc");
  EXPECT_EQ(multipart_boundary("Multipart/Form-Data; boundary=\"a b\"").value_or(""), "a b");
  EXPECT_FALSE(multipart_boundary("multipart/form-data"));
  EXPECT_FALSE(multipart_boundary("application/json; boundary=x"));
}

TEST(Target, SplitsAndDecodes) {
  const auto target = parse_target("/api/v1/jobs?state=queued&params=%7B%22rays%22%3A32%7D&x");
  EXPECT_EQ(target.path, "/api/v1/jobs");
  EXPECT_EQ(target.get("state").value_or(""), "queued");
  EXPECT_EQ(target.get("params").value_or(""), R"({"rays":32})");
  EXPECT_EQ(target.get("x").value_or("none"), "");
  EXPECT_THROW(parse_target("/a?b=%4"), std::invalid_argument);
}

TEST(Filename, KeepsOnlyASafeBaseName) {
  EXPECT_EQ(sanitize_filename("../../etc/passwd"), "passwd");
  EXPECT_EQ(sanitize_filename("C:\\scans\\bunny.ply"), "bunny.ply");
  EXPECT_EQ(sanitize_filename(std::string("a\0b.ply", 7)), "a_b.ply");
  EXPECT_EQ(sanitize_filename(".."), "upload");
  EXPECT_EQ(sanitize_filename(""), "upload");
}

TEST(Config, FlagsOverrideTheFileAndNonLoopbackNeedsTokens) {
  const char* argv[] = {"countershade-server", "--listen", "127.0.0.1:0", "--workers", "3",
                        "--data-dir",          "/tmp/x"};
  const auto config = config_from_command_line(7, argv);
  EXPECT_EQ(config.listen_port, 0);
  EXPECT_EQ(config.workers, 3);
  EXPECT_EQ(config.data_dir, "/tmp/x");
  EXPECT_EQ(config.upload_limit_bytes, 1ull << 30);
  const char* open[] = {"countershade-server", "--listen", "0.0.0.0:8080"};
  EXPECT_THROW(config_from_command_line(3, open), ConfigError);
  ServerConfig from_json;
  EXPECT_THROW(apply_config_json(from_json, {{"worker", 2}}), ConfigError);
  apply_config_json(from_json, {{"// note", "comments are allowed"},
                                {"upload_limit_bytes", 1000},
                                {"tokens", {"0123456789abcdef"}}});
  EXPECT_EQ(from_json.upload_limit_bytes, 1000u);
  EXPECT_TRUE(from_json.auth_required());
}

TEST(Config, ARoleOtherThanAllNeedsASharedStore) {
  const char* worker[] = {"countershade-server", "--role", "worker"};
  try {
    config_from_command_line(3, worker);
    FAIL() << "a worker on the SQLite store was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("role: worker needs a store shared by nodes"),
              std::string::npos)
        << e.what();
  }
  const char* api[] = {"countershade-server", "--role=api"};
  EXPECT_THROW(config_from_command_line(2, api), ConfigError);
  const char* typo[] = {"countershade-server", "--role", "workers"};
  EXPECT_THROW(config_from_command_line(3, typo), ConfigError);
  const char* shared[] = {"countershade-server", "--role", "worker", "--store",
                          "postgresql://db.example/jobs"};
  EXPECT_EQ(config_from_command_line(5, shared).role, countershade::server::ServerRole::worker);
  ServerConfig heartbeat_too_slow;
  apply_config_json(heartbeat_too_slow, {{"lease_seconds", 10}, {"heartbeat_seconds", 10}});
  EXPECT_THROW(validate(heartbeat_too_slow), ConfigError);
}

TEST(Config, TheExampleConfigLoads) {
  ServerConfig config;
  apply_config_file(config, COUNTERSHADE_EXAMPLE_CONFIG);
  EXPECT_EQ(config.listen_port, 8080);
  EXPECT_TRUE(config.auth_required());
}

TEST(Auth, BearerAndApiKey) {
  const Authenticator off({});
  EXPECT_TRUE(off.allows("", ""));
  const Authenticator on({"0123456789abcdef-token"});
  EXPECT_TRUE(on.allows("Bearer 0123456789abcdef-token", ""));
  EXPECT_TRUE(on.allows("", "0123456789abcdef-token"));
  EXPECT_FALSE(on.allows("Bearer 0123456789abcdef-tokeN", ""));
  EXPECT_FALSE(on.allows("0123456789abcdef-token", ""));
  EXPECT_FALSE(on.allows("", ""));
}

TEST(JobId, RandomHex128) {
  const auto a = new_job_id();
  const auto b = new_job_id();
  EXPECT_TRUE(is_valid_job_id(a));
  EXPECT_NE(a, b);
  EXPECT_FALSE(is_valid_job_id("../" + a.substr(3)));
}

TEST(ApiTypes, JobAndEventRoundTrip) {
  api::Job job;
  job.id = new_job_id();
  job.state = api::JobState::failed;
  job.error = api::JobError{"unreadable_mesh", "bad"};
  job.created_at_ms = 1'765'620'000'123;
  job.started_at_ms = 1'765'620'001'000;
  const api::Job back = nlohmann::json(job).get<api::Job>();
  EXPECT_EQ(back.id, job.id);
  EXPECT_EQ(back.state, job.state);
  EXPECT_EQ(back.error->code, "unreadable_mesh");
  EXPECT_EQ(back.created_at_ms, job.created_at_ms);
  EXPECT_EQ(back.started_at_ms, job.started_at_ms);
  api::JobEvent event;
  event.id = 4;
  event.progress_index = 12;
  event.type = api::JobEventType::progress;
  EXPECT_EQ(api::sse_id(event), "4.12");
  EXPECT_EQ(api::state_id_of("4.12").value_or(0), 4u);
  EXPECT_FALSE(api::state_id_of("x"));
  EXPECT_EQ(nlohmann::json(event).get<api::JobEvent>().progress_index, 12u);
}

// Two connections answered one after the other whose write handlers ran the other way round
// (a loaded machine): the one answered first is still the one idle longest.
TEST(IdleConnections, TheConnectionAnsweredFirstIsClosedFirstWhicheverIsListedFirst) {
  using Kind = IdleConnections::Kind;
  IdleConnections idle;
  std::vector<std::string> closed;
  const auto answered_first = idle.stamp();
  const auto answered_second = idle.stamp();
  idle.add([&](std::uint64_t) { closed.push_back("silent"); }, Kind::silent);
  idle.add([&](std::uint64_t) { closed.push_back("second"); }, Kind::between_requests,
           answered_second);
  idle.add([&](std::uint64_t) { closed.push_back("first"); }, Kind::between_requests,
           answered_first);
  EXPECT_EQ(idle.count(Kind::between_requests), 2u);
  EXPECT_EQ(idle.count(Kind::silent), 1u);
  EXPECT_TRUE(idle.close_oldest());
  EXPECT_TRUE(idle.close_oldest());
  EXPECT_FALSE(idle.close_oldest()) << "a silent connection is never closed for room";
  EXPECT_EQ(closed, (std::vector<std::string>{"first", "second"}));
  EXPECT_EQ(idle.count(Kind::between_requests), 0u);
}

// A close is told the ticket it was chosen under: the connection compares it with its own, so
// one that began a request, was answered and is idle anew (a newer ticket) stays open.
TEST(IdleConnections, CloseIsToldTheTicketItWasChosenUnder) {
  IdleConnections idle;
  std::vector<std::uint64_t> told;
  const auto older = idle.add([&](std::uint64_t ticket) { told.push_back(ticket); });
  const auto newer = idle.add([&](std::uint64_t ticket) { told.push_back(ticket); });
  EXPECT_LT(older, newer);
  EXPECT_TRUE(idle.close_oldest());
  idle.drain();
  EXPECT_EQ(told, (std::vector<std::uint64_t>{older, newer}));
  EXPECT_EQ(idle.add([](std::uint64_t) {}), 0u) << "draining: no connection is listed";
}

}  // namespace
}  // namespace countershade::server
