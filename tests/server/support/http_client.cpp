#include "support/http_client.h"

#include <stdexcept>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

namespace countershade::testing {
namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace net = boost::asio;
using tcp = net::ip::tcp;

beast::tcp_stream connect(net::io_context& ioc, std::uint16_t port, std::chrono::seconds timeout) {
  beast::tcp_stream stream(ioc);
  stream.expires_after(timeout);
  stream.connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port));
  return stream;
}

template <typename Message>
HttpResponse convert(const Message& message) {
  HttpResponse response;
  response.status = message.result_int();
  for (const auto& field : message) {
    std::string name(field.name_string());
    for (auto& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    response.headers[name] = std::string(field.value());
  }
  return response;
}

// Synchronous operations on a tcp_stream honour expires_after only through async calls, so
// each blocking step runs the io_context with the stream's deadline.
template <typename Operation>
void run_with_deadline(net::io_context& ioc, Operation operation) {
  beast::error_code result = net::error::would_block;
  operation([&](beast::error_code ec, std::size_t) { result = ec; });
  ioc.restart();
  ioc.run();
  if (result && result != http::error::end_of_stream) throw beast::system_error(result);
}

}  // namespace

std::string HttpResponse::header(const std::string& name) const {
  const auto it = headers.find(name);
  return it == headers.end() ? "" : it->second;
}

HttpResponse http_request(std::uint16_t port, const HttpRequest& request,
                          std::chrono::seconds timeout) {
  net::io_context ioc;
  auto stream = connect(ioc, port, timeout);
  http::request<http::string_body> message{http::string_to_verb(request.method), request.target,
                                           11};
  message.set(http::field::host, "127.0.0.1");
  for (const auto& [name, value] : request.headers) message.set(name, value);
  message.body() = request.body;
  message.prepare_payload();
  run_with_deadline(ioc, [&](auto handler) { http::async_write(stream, message, handler); });
  beast::flat_buffer buffer;
  http::response_parser<http::string_body> parser;
  parser.body_limit(1ull << 32);
  run_with_deadline(ioc, [&](auto handler) { http::async_read(stream, buffer, parser, handler); });
  auto response = convert(parser.get());
  response.body = parser.get().body();
  return response;
}

HttpResponse http_get(std::uint16_t port, const std::string& target,
                      const std::map<std::string, std::string>& headers) {
  return http_request(port, {"GET", target, headers, ""});
}

std::optional<HttpResponse> raw_exchange(std::uint16_t port, const std::string& bytes,
                                         std::chrono::seconds timeout) {
  net::io_context ioc;
  auto stream = connect(ioc, port, timeout);
  run_with_deadline(ioc,
                    [&](auto handler) { net::async_write(stream, net::buffer(bytes), handler); });
  beast::flat_buffer buffer;
  http::response_parser<http::string_body> parser;
  try {
    run_with_deadline(ioc,
                      [&](auto handler) { http::async_read(stream, buffer, parser, handler); });
  } catch (const beast::system_error&) {
    return std::nullopt;
  }
  auto response = convert(parser.get());
  response.body = parser.get().body();
  return response;
}

namespace {

// The events of an event stream's body; an event not yet ended by its blank line (the
// connection was cut in it) is left out.
std::vector<SseEvent> parse_events(const std::string& text) {
  std::vector<SseEvent> events;
  std::size_t pos = 0;
  while (pos < text.size()) {
    auto end = text.find("\n\n", pos);
    if (end == std::string::npos) break;
    SseEvent event;
    bool any = false;
    std::size_t line_start = pos;
    while (line_start < end) {
      auto line_end = text.find('\n', line_start);
      if (line_end == std::string::npos || line_end > end) line_end = end;
      const std::string line = text.substr(line_start, line_end - line_start);
      if (line.rfind("id: ", 0) == 0) event.id = line.substr(4), any = true;
      if (line.rfind("event: ", 0) == 0) event.event = line.substr(7), any = true;
      if (line.rfind("data: ", 0) == 0) event.data = nlohmann::json::parse(line.substr(6));
      line_start = line_end + 1;
    }
    if (any) events.push_back(std::move(event));
    pos = end + 2;
  }
  return events;
}

// Reads the stream into `parser`; throws when the connection fails or is cut.
void read_stream(std::uint16_t port, const std::string& target,
                 const std::map<std::string, std::string>& headers, std::chrono::seconds timeout,
                 http::response_parser<http::string_body>& parser) {
  net::io_context ioc;
  auto stream = connect(ioc, port, timeout);
  http::request<http::empty_body> message{http::verb::get, target, 11};
  message.set(http::field::host, "127.0.0.1");
  message.set(http::field::accept, "text/event-stream");
  for (const auto& [name, value] : headers) message.set(name, value);
  run_with_deadline(ioc, [&](auto handler) { http::async_write(stream, message, handler); });
  beast::flat_buffer buffer;
  parser.body_limit(1ull << 30);
  run_with_deadline(ioc, [&](auto handler) { http::async_read(stream, buffer, parser, handler); });
}

}  // namespace

std::vector<SseEvent> read_events(std::uint16_t port, const std::string& target,
                                  const std::map<std::string, std::string>& headers,
                                  std::chrono::seconds timeout) {
  http::response_parser<http::string_body> parser;
  read_stream(port, target, headers, timeout, parser);
  if (parser.get().result_int() != 200) {
    throw std::runtime_error("event stream answered " + std::to_string(parser.get().result_int()) +
                             ": " + parser.get().body());
  }
  return parse_events(parser.get().body());
}

EventsRead read_events_until_cut(std::uint16_t port, const std::string& target,
                                 const std::map<std::string, std::string>& headers,
                                 std::chrono::seconds timeout) {
  http::response_parser<http::string_body> parser;
  EventsRead read;
  try {
    read_stream(port, target, headers, timeout, parser);
  } catch (const beast::system_error&) {
    read.cut = true;
  }
  if (!read.cut && parser.get().result_int() != 200) {
    throw std::runtime_error("event stream answered " + std::to_string(parser.get().result_int()) +
                             ": " + parser.get().body());
  }
  if (parser.is_header_done()) read.events = parse_events(parser.get().body());
  return read;
}

std::string multipart_body(
    const std::string& boundary,
    const std::vector<std::tuple<std::string, std::string, std::string>>& parts) {
  std::string body;
  for (const auto& [name, filename, content] : parts) {
    body += "--" + boundary + "\r\nContent-Disposition: form-data; name=\"" + name + "\"";
    if (!filename.empty()) body += "; filename=\"" + filename + "\"";
    body += "\r\n";
    if (!filename.empty()) body += "Content-Type: application/octet-stream\r\n";
    body += "\r\n" + content + "\r\n";
  }
  body += "--" + boundary + "--\r\n";
  return body;
}

}  // namespace countershade::testing
