#include "server/http/event_stream.h"

#include <boost/asio/dispatch.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/write.hpp>

namespace countershade::server {
namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace net = boost::asio;

const std::string kEnd = "\x01end";  // marker in the queue: write the last chunk

}  // namespace

EventStream::EventStream(beast::tcp_stream&& stream, EventSource& source, std::string job_id,
                         std::uint64_t after_state_event, std::chrono::seconds heartbeat,
                         std::shared_ptr<void> connection_lease)
    : stream_(std::move(stream)),
      source_(source),
      job_id_(std::move(job_id)),
      last_state_event_(after_state_event),
      heartbeat_(heartbeat),
      timer_(stream_.get_executor()),
      header_(http::status::ok, 11),
      serializer_(header_),
      connection_lease_(std::move(connection_lease)) {
  header_.set(http::field::content_type, "text/event-stream");
  header_.set(http::field::cache_control, "no-cache");
  header_.set("X-Accel-Buffering", "no");
  header_.keep_alive(false);
  header_.chunked(true);
}

EventStream::~EventStream() = default;

void EventStream::run() {
  net::dispatch(stream_.get_executor(), [self = shared_from_this()] { self->start(); });
}

void EventStream::start() {
  stream_.expires_never();
  std::weak_ptr<EventStream> weak = shared_from_this();
  auto executor = stream_.get_executor();
  // Live first, then the stored history: an event in between arrives twice and is dropped.
  subscription_ = source_.events().subscribe(
      job_id_,
      [weak, executor](const api::JobEvent& e) {
        net::post(executor, [weak, e] {
          if (auto self = weak.lock()) self->on_event(e);
        });
      },
      [weak, executor] {
        net::post(executor, [weak] {
          if (auto self = weak.lock()) self->on_server_stopping();
        });
      });
  for (const auto& event : source_.events_after(job_id_, last_state_event_)) on_event(event);
  if (!finishing_ && !waiting_for_print_) {
    // Resumed after the terminal event: nothing of the history is left to send.
    const auto finished = source_.finished(job_id_);
    if (!finished) {
      finish();
    } else if (*finished) {
      on_finished();
    }
  }
  http::async_write_header(stream_, serializer_,
                           [self = shared_from_this()](beast::error_code ec, std::size_t) {
                             if (ec) return self->close();
                             self->header_written_ = true;
                             self->write_next();
                           });
  arm_heartbeat();
  watch_for_close();
}

void EventStream::on_event(const api::JobEvent& event) {
  if (closed_ || finishing_) return;
  if (event.type == api::JobEventType::state) {
    if (event.id <= last_state_event_) return;
    last_state_event_ = event.id;
  } else if (event.id < last_state_event_) {
    return;  // progress of an earlier state
  }
  send(api::to_sse(event));
  if (event.type == api::JobEventType::state && api::is_terminal(event.state)) {
    on_finished();
  } else if (event.type == api::JobEventType::auto_print && !event.auto_print_retry &&
             waiting_for_print_) {
    finish();  // spooled
  }
}

void EventStream::on_finished() {
  if (source_.auto_print_pending(job_id_)) {
    waiting_for_print_ = true;
    // A client that connects while the print waits learns of it at once, not at the next try.
    if (const auto wait = source_.auto_print_wait_event(job_id_)) send(api::to_sse(*wait));
    return;
  }
  finish();
}

void EventStream::finish() {
  if (finishing_) return;
  finishing_ = true;
  pending_.push_back(kEnd);
  write_next();
}

void EventStream::on_server_stopping() {
  if (closed_ || finishing_) return;
  // A last event that says why the stream ends, and when to come back: EventSource
  // reconnects after `retry` with Last-Event-ID, and the restarted server resumes from it.
  send("event: stopping\nretry: 5000\ndata: {\"reason\": \"the server is stopping\"}\n\n");
  finish();
}

void EventStream::send(std::string text) {
  pending_.push_back(std::move(text));
  write_next();
}

void EventStream::write_next() {
  if (!header_written_ || writing_ || pending_.empty() || closed_) return;
  writing_ = true;
  auto done = [self = shared_from_this()](beast::error_code ec, std::size_t) {
    self->writing_ = false;
    const bool was_end = self->pending_.front() == kEnd;
    self->pending_.pop_front();
    if (ec || was_end) return self->close();
    self->write_next();
  };
  stream_.expires_after(heartbeat_ * 2);
  if (pending_.front() == kEnd) {
    net::async_write(stream_, http::make_chunk_last(), std::move(done));
  } else {
    net::async_write(stream_, http::make_chunk(net::buffer(pending_.front())), std::move(done));
  }
}

void EventStream::arm_heartbeat() {
  timer_.expires_after(heartbeat_);
  timer_.async_wait([weak = std::weak_ptr<EventStream>(shared_from_this())](beast::error_code ec) {
    auto self = weak.lock();
    if (ec || !self || self->closed_) return;
    if (self->pending_.empty() && !self->finishing_) self->send(": keep-alive\n\n");
    self->arm_heartbeat();
  });
}

void EventStream::watch_for_close() {
  // The client sends nothing on an event stream: any read completing means it went away.
  stream_.socket().async_read_some(net::buffer(sink_),
                                   [self = shared_from_this()](beast::error_code ec, std::size_t) {
                                     if (ec) return self->close();
                                     self->watch_for_close();
                                   });
}

void EventStream::close() {
  if (closed_) return;
  closed_ = true;
  subscription_.reset();
  timer_.cancel();
  beast::error_code ignored;
  stream_.socket().shutdown(net::ip::tcp::socket::shutdown_both, ignored);
  stream_.socket().close(ignored);
}

}  // namespace countershade::server
