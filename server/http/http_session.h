#pragma once
// One HTTP/1.1 connection on its own strand. Each request starts from a fresh header parser;
// the route decides how the body is read: an upload streams through a 64 KiB buffer into its
// file with the upload limit set before any body byte arrives and a timeout that restarts on
// every chunk (progress, not a fixed total); other requests are read whole under a small
// limit. Responses come from the Router; an event stream takes the connection over.
//
// Against hostile clients: a keep-alive connection waits idle_timeout for a request's first
// byte, then the whole header must arrive within header_timeout (trickling bytes does not
// extend it); the header is bounded in bytes and in fields (431); a Transfer-Encoding other
// than chunked, or one with Content-Length, is 400. Bytes after a body are the next request,
// parsed and authenticated as any other. The connection holds a lease on the listener's
// connection count; without one (over max_connections) it is answered 503. Waiting for a
// keep-alive request it is listed as idle, to be closed first when the server is at its limit.
// Closing after an error drains what the client still sends, for a bounded time, so the answer is
// not lost to a reset.

#include <array>
#include <cstdint>
#include <memory>
#include <optional>

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include "server/http/session_context.h"

namespace countershade::server {

class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  /// connection_lease: held while the connection is open; nullptr refuses it with 503.
  HttpSession(boost::asio::ip::tcp::socket&& socket, const SessionContext& context,
              std::shared_ptr<void> connection_lease);
  ~HttpSession();
  HttpSession(const HttpSession&) = delete;
  HttpSession& operator=(const HttpSession&) = delete;
  void run();

 private:
  void refuse();
  void read_header();
  /// A new connection waits for its first byte: a drain may close it. False when draining.
  bool watch_silence();
  void on_first_bytes(boost::beast::error_code ec, std::size_t bytes);
  void start_header_read();
  void on_header(boost::beast::error_code ec, std::size_t bytes);
  void read_small_body();
  void on_small_body(boost::beast::error_code ec, std::size_t bytes);
  void answer_later(DeferredResponse& deferred);
  void start_upload();
  void read_upload_chunk();
  void on_upload_chunk(boost::beast::error_code ec, std::size_t bytes);
  void answer_error(const ApiError& error, bool keep_alive);
  template <typename Response>
  void write(Response&& response);
  template <typename Serializer>
  void write_some(Serializer* serializer, bool close_after);
  void on_write(bool close, boost::beast::error_code ec, std::size_t bytes);
  void close();
  void drain();

  boost::beast::tcp_stream stream_;
  boost::beast::flat_buffer buffer_;
  const SessionContext& context_;
  bool first_request_ = true;
  unsigned version_ = 11;  // of the request being answered
  std::optional<http::request_parser<http::empty_body>> header_parser_;
  std::optional<http::request_parser<http::string_body>> small_parser_;
  std::optional<http::request_parser<http::buffer_body>> upload_parser_;
  std::optional<UploadStart> upload_;
  std::unique_ptr<std::array<char, 64 * 1024>> chunk_;
  std::shared_ptr<void> response_;  // the response being written
  std::shared_ptr<void> connection_lease_;
  std::size_t drained_bytes_ = 0;
  std::uint64_t idle_ticket_ = 0;   // while waiting for a keep-alive request (idle_connections.h)
  std::uint64_t answer_stamp_ = 0;  // taken as the last piece of an answer was being sent
};

}  // namespace countershade::server
