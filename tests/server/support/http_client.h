#pragma once
// A small blocking HTTP/1.1 client on Beast for the server tests: whole requests, raw bytes
// (to send a header without its body), and Server-Sent Event streams. Every call has a deadline.

#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace countershade::testing {

struct HttpResponse {
  unsigned status = 0;
  std::map<std::string, std::string> headers;  // lower-case names
  std::string body;

  nlohmann::json json() const { return nlohmann::json::parse(body); }
  std::string header(const std::string& name) const;
};

struct HttpRequest {
  std::string method = "GET";
  std::string target = "/";
  std::map<std::string, std::string> headers;
  std::string body;
};

HttpResponse http_request(std::uint16_t port, const HttpRequest& request,
                          std::chrono::seconds timeout = std::chrono::seconds(30));
HttpResponse http_get(std::uint16_t port, const std::string& target,
                      const std::map<std::string, std::string>& headers = {});

/// Sends `bytes` as they are, then reads one response (or nullopt if the server closed first).
std::optional<HttpResponse> raw_exchange(std::uint16_t port, const std::string& bytes,
                                         std::chrono::seconds timeout = std::chrono::seconds(10));

struct SseEvent {
  std::string id;
  std::string event;
  nlohmann::json data;
};

/// Reads an event stream until the server ends it (or the deadline); returns the events.
std::vector<SseEvent> read_events(std::uint16_t port, const std::string& target,
                                  const std::map<std::string, std::string>& headers = {},
                                  std::chrono::seconds timeout = std::chrono::seconds(60));

/// The same for a stream the server may be killed under: the whole events received before the
/// connection was refused or cut (`cut`), instead of an exception.
struct EventsRead {
  std::vector<SseEvent> events;
  bool cut = false;
};
EventsRead read_events_until_cut(std::uint16_t port, const std::string& target,
                                 const std::map<std::string, std::string>& headers = {},
                                 std::chrono::seconds timeout = std::chrono::seconds(60));

/// A multipart/form-data body with the given boundary: (name, filename or "", content).
std::string multipart_body(
    const std::string& boundary,
    const std::vector<std::tuple<std::string, std::string, std::string>>& parts);

}  // namespace countershade::testing
