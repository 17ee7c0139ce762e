#include "server/http/http_session.h"

#include <limits>

#include <boost/asio/dispatch.hpp>
#include <boost/asio/post.hpp>
#include <boost/beast/core/string.hpp>

#include "server/http/event_stream.h"
#include "server/jobs/client_paths.h"
#include "server/log.h"

namespace countershade::server {
namespace {

namespace beast = boost::beast;
namespace net = boost::asio;

// After an error answer, what the client still sends is read and dropped for this long (or
// this many bytes), so that closing does not reset the connection under the answer.
constexpr auto kLingerTime = std::chrono::seconds(2);
constexpr std::size_t kLingerBytes = 4 * 1024 * 1024;

}  // namespace

HttpSession::HttpSession(net::ip::tcp::socket&& socket, const SessionContext& context,
                         std::shared_ptr<void> connection_lease)
    : stream_(std::move(socket)),
      context_(context),
      connection_lease_(std::move(connection_lease)) {}

HttpSession::~HttpSession() {
  // An io_context stopped while the connection was idle never completes its read.
  if (idle_ticket_ != 0) context_.idle.remove(idle_ticket_);
}

void HttpSession::run() {
  // On the connection's strand from the first operation on.
  net::dispatch(stream_.get_executor(), [self = shared_from_this()] {
    if (!self->connection_lease_) return self->refuse();
    self->read_header();
  });
}

void HttpSession::refuse() {
  answer_error(ApiError(http::status::service_unavailable, "too_many_connections",
                        "the server has " + std::to_string(context_.config.max_connections) +
                            " connections open, its limit; retry later"),
               false);
}

void HttpSession::read_header() {
  header_parser_.emplace();
  header_parser_->header_limit(static_cast<std::uint32_t>(context_.config.header_limit_bytes));
  // This parser reads no body; the limit is set, per route, on the parser that will, before
  // any body byte. Without this the default 1 MB limit refuses large uploads' headers. (Not
  // boost::none: Beast 1.74 compares Content-Length > none as true and refuses every body.)
  header_parser_->body_limit(std::numeric_limits<std::uint64_t>::max());
  if (first_request_ || buffer_.size() > 0) {
    // A new connection's first request, or a pipelined one already here: the header clock
    // runs from now.
    const bool silent = first_request_ && buffer_.size() == 0;
    first_request_ = false;
    if (silent && !watch_silence()) return close();
    return start_header_read();
  }
  // Keep-alive: wait up to the idle timeout for the next request's first byte; meanwhile the
  // connection may be closed for a new client when the server is at its connection limit.
  // Idle since its answer went out (answer_stamp_), not since this handler ran.
  stream_.expires_after(context_.config.idle_timeout);
  idle_ticket_ = context_.idle.add(
      [weak = weak_from_this()](std::uint64_t ticket) {
        if (auto self = weak.lock()) {
          net::post(self->stream_.get_executor(), [self, ticket] {
            // Only if still idle under that ticket: a request whose first bytes came meanwhile
            // is served, not cut, and so is the connection idle anew after its answer.
            if (self->idle_ticket_ == ticket) self->stream_.close();
          });
        }
      },
      IdleConnections::Kind::between_requests, answer_stamp_);
  if (idle_ticket_ == 0) return close();  // the server is draining: no next request
  stream_.async_read_some(
      buffer_.prepare(4096),
      beast::bind_front_handler(&HttpSession::on_first_bytes, shared_from_this()));
}

bool HttpSession::watch_silence() {
  // Until its first byte arrives a new connection holds nothing up but a drain: the drain
  // closes it (through IdleConnections) rather than wait out its header timeout.
  idle_ticket_ = context_.idle.add(
      [weak = weak_from_this()](std::uint64_t ticket) {
        if (auto self = weak.lock()) {
          net::post(self->stream_.get_executor(), [self, ticket] {
            // A request whose first bytes came meanwhile is served, not cut.
            if (self->idle_ticket_ == ticket && !self->header_parser_->got_some()) {
              self->stream_.close();
            }
          });
        }
      },
      IdleConnections::Kind::silent);
  return idle_ticket_ != 0;  // 0: the server is draining already
}

void HttpSession::on_first_bytes(beast::error_code ec, std::size_t bytes) {
  context_.idle.remove(idle_ticket_);
  idle_ticket_ = 0;
  // An idle connection that times out, that the client closes or that makes room for a new
  // client just ends.
  if (ec) return;
  buffer_.commit(bytes);
  start_header_read();
}

void HttpSession::start_header_read() {
  // One deadline for the whole header: a client trickling bytes is cut off, not kept alive.
  stream_.expires_after(context_.config.header_timeout);
  http::async_read_header(stream_, buffer_, *header_parser_,
                          beast::bind_front_handler(&HttpSession::on_header, shared_from_this()));
}

void HttpSession::on_header(beast::error_code ec, std::size_t) {
  if (idle_ticket_ != 0) {  // a first request's header, watched while silent
    context_.idle.remove(idle_ticket_);
    idle_ticket_ = 0;
  }
  if (ec == http::error::end_of_stream) return close();
  if (ec == http::error::header_limit) {
    return answer_error(ApiError(http::status::request_header_fields_too_large, "header_too_large",
                                 "the request header is over the limit of " +
                                     std::to_string(context_.config.header_limit_bytes) +
                                     " bytes (request line included)"),
                        false);
  }
  if (ec) {
    // A timed-out stream is already closed; anything else malformed gets its 400.
    if (ec != beast::error::timeout && ec != net::error::operation_aborted &&
        ec != net::error::connection_reset) {
      answer_error(
          ApiError(http::status::bad_request, "bad_request", "malformed request: " + ec.message()),
          false);
    }
    return;
  }
  const auto& header = header_parser_->get();
  version_ = header.version();
  const auto fields = static_cast<std::size_t>(std::distance(header.begin(), header.end()));
  if (fields > context_.config.max_header_fields) {
    return answer_error(
        ApiError(http::status::request_header_fields_too_large, "too_many_header_fields",
                 "the request has " + std::to_string(fields) +
                     " header fields, over the limit of " +
                     std::to_string(context_.config.max_header_fields)),
        false);
  }
  // Beast refuses chunked with Content-Length; a coding other than a final "chunked" would
  // leave the body's length to guesswork (RFC 9112 6.3), the root of request smuggling.
  if (header.find(http::field::transfer_encoding) != header.end() && !header.chunked()) {
    return answer_error(
        ApiError(http::status::bad_request, "bad_transfer_encoding",
                 "Transfer-Encoding must be exactly 'chunked'", "Transfer-Encoding"),
        false);
  }
  stream_.expires_after(context_.config.header_timeout);
  const auto kind = context_.router.match(header_parser_->get());
  if (kind == RouteKind::upload) return start_upload();
  read_small_body();
}

void HttpSession::read_small_body() {
  small_parser_.emplace(std::move(*header_parser_));
  small_parser_->body_limit(context_.config.request_body_limit_bytes);
  http::async_read(stream_, buffer_, *small_parser_,
                   beast::bind_front_handler(&HttpSession::on_small_body, shared_from_this()));
}

void HttpSession::on_small_body(beast::error_code ec, std::size_t) {
  if (ec == http::error::body_limit) {
    return answer_error(ApiError(http::status::payload_too_large, "body_too_large",
                                 "the request body is too large"),
                        false);
  }
  if (ec) return close();
  auto result = context_.router.handle(small_parser_->release());
  small_parser_.reset();
  if (auto* start = std::get_if<EventStreamStart>(&result)) {
    std::make_shared<EventStream>(std::move(stream_), *start->source, start->job_id,
                                  start->after_state_event, context_.config.sse_heartbeat,
                                  std::move(connection_lease_))
        ->run();
    return;
  }
  if (auto* deferred = std::get_if<DeferredResponse>(&result)) return answer_later(*deferred);
  std::visit(
      [this](auto& response) {
        using Alternative = std::decay_t<decltype(response)>;
        if constexpr (!std::is_same_v<Alternative, EventStreamStart> &&
                      !std::is_same_v<Alternative, DeferredResponse>) {
          write(std::move(response));
        }
      },
      result);
}

void HttpSession::answer_later(DeferredResponse& deferred) {
  // The reply comes from another thread: back onto this connection's strand to write it.
  deferred.start([self = shared_from_this()](DeferredResponse::Ready ready) {
    auto shared = std::make_shared<DeferredResponse::Ready>(std::move(ready));
    net::post(self->stream_.get_executor(), [self, shared] {
      // The deadline set for the request ran on while the answer was made.
      self->stream_.expires_after(self->context_.config.header_timeout);
      std::visit([&](auto& response) { self->write(std::move(response)); }, *shared);
    });
  });
}

void HttpSession::start_upload() {
  try {
    upload_.emplace(context_.router.begin_upload(header_parser_->get()));
  } catch (const ApiError& error) {
    // Answered from the headers alone: the body is never read, so the connection closes.
    return answer_error(error, false);
  }
  const bool expects_continue =
      beast::iequals(header_parser_->get()[http::field::expect], "100-continue");
  upload_parser_.emplace(std::move(*header_parser_));
  upload_parser_->body_limit(context_.config.upload_limit_bytes);
  chunk_ = std::make_unique<std::array<char, 64 * 1024>>();
  if (!expects_continue) return read_upload_chunk();
  auto go_on = std::make_shared<http::response<http::empty_body>>(http::status::continue_,
                                                                  upload_parser_->get().version());
  http::async_write(stream_, *go_on,
                    [self = shared_from_this(), go_on](beast::error_code ec, std::size_t) {
                      if (ec) {
                        self->upload_.reset();
                        return self->close();
                      }
                      self->read_upload_chunk();
                    });
}

void HttpSession::read_upload_chunk() {
  auto& body = upload_parser_->get().body();
  body.data = chunk_->data();
  body.size = chunk_->size();
  // The timeout tracks progress: it restarts with every chunk, whatever the upload's size.
  stream_.expires_after(context_.config.upload_stall_timeout);
  http::async_read(stream_, buffer_, *upload_parser_,
                   beast::bind_front_handler(&HttpSession::on_upload_chunk, shared_from_this()));
}

void HttpSession::on_upload_chunk(beast::error_code ec, std::size_t) {
  if (ec == http::error::need_buffer) ec = {};
  if (ec == http::error::body_limit) {
    upload_.reset();
    return answer_error(ApiError(http::status::payload_too_large, "upload_too_large",
                                 "the upload is over the limit of " +
                                     std::to_string(context_.config.upload_limit_bytes) + " bytes",
                                 "Content-Length"),
                        false);
  }
  if (ec) {
    log_line("info", "upload " + upload_->job_id + ": connection lost: " + ec.message());
    upload_.reset();
    return close();
  }
  const auto received = chunk_->size() - upload_parser_->get().body().size;
  try {
    upload_->receiver->feed(std::string_view(chunk_->data(), received));
  } catch (const ApiError& error) {
    upload_.reset();
    return answer_error(error, false);
  } catch (const std::exception& e) {
    log_line("error", "upload " + upload_->job_id + ": " + e.what());
    const auto message = hide_server_paths(
        e.what(), {context_.config.data_dir, upload_->job_id, upload_->receiver->filename()});
    upload_.reset();
    return answer_error(ApiError(http::status::insufficient_storage, "io_error", message), false);
  }
  if (!upload_parser_->is_done()) return read_upload_chunk();
  stream_.expires_after(context_.config.header_timeout);
  auto deferred = context_.router.finish_upload(std::move(*upload_), upload_parser_->get());
  upload_.reset();
  chunk_.reset();
  answer_later(deferred);
}

void HttpSession::answer_error(const ApiError& error, bool keep_alive) {
  write(context_.router.error_response(error, version_, keep_alive));
}

template <typename Response>
void HttpSession::write(Response&& response) {
  context_.metrics.count_response(response.result_int());
  using Message = std::decay_t<Response>;
  struct Writing {
    Message message;
    http::serializer<false, typename Message::body_type, typename Message::fields_type> serializer{
        message};
    explicit Writing(Message&& m) : message(std::move(m)) {}
  };
  auto writing = std::make_shared<Writing>(std::forward<Response>(response));
  response_ = writing;  // alive until on_write
  write_some(&writing->serializer, writing->message.need_eof());
}

template <typename Serializer>
void HttpSession::write_some(Serializer* serializer, bool close_after) {
  // The deadline restarts with every piece sent, as an upload's does with every piece
  // received: a large result reaches a slow client; a client that stops reading is cut off.
  stream_.expires_after(context_.config.header_timeout);
  // Taken before the bytes go out: if these are the answer's last, the connection is idle
  // from here in the order of idleness (idle_connections.h).
  answer_stamp_ = context_.idle.stamp();
  http::async_write_some(
      stream_, *serializer,
      [self = shared_from_this(), serializer, close_after](beast::error_code ec, std::size_t) {
        if (ec || serializer->is_done()) return self->on_write(close_after, ec, 0);
        self->write_some(serializer, close_after);
      });
}

void HttpSession::on_write(bool close_after, beast::error_code ec, std::size_t) {
  response_.reset();
  if (ec) return;
  if (close_after) return close();
  read_header();
}

void HttpSession::close() {
  beast::error_code ignored;
  stream_.socket().shutdown(net::ip::tcp::socket::shutdown_send, ignored);
  // Lingering close (RFC 9112 9.6): closing with unread bytes would send a reset, which can
  // destroy the answer in the client's receive buffer before it is read.
  stream_.expires_after(kLingerTime);
  buffer_.clear();
  drain();
}

void HttpSession::drain() {
  stream_.async_read_some(buffer_.prepare(16 * 1024),
                          [self = shared_from_this()](beast::error_code ec, std::size_t bytes) {
                            self->drained_bytes_ += bytes;
                            if (ec || self->drained_bytes_ > kLingerBytes) {
                              beast::error_code ignored;
                              self->stream_.socket().close(ignored);
                              return;
                            }
                            self->drain();
                          });
}

}  // namespace countershade::server
