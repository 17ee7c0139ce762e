#pragma once
// GET /api/v1/jobs/{id}/events and /api/v1/builds/{id}/events: a Server-Sent Event stream that owns
// its connection. It subscribes to live events first, then replays the stored state events after
// the client's Last-Event-ID, skipping live duplicates, so nothing falls in the gap between the
// two. The body is chunked; comments keep an idle stream alive; it ends after the terminal state,
// or after an `event: stopping` when the server stops. A job that succeeded with a print request
// not yet spooled keeps its stream open past "succeeded": auto_print events show the print
// waiting to be retried, and the stream ends after the one that says it is spooled.

#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <string>

#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include "api/job_event.h"
#include "server/jobs/event_hub.h"
#include "server/jobs/event_source.h"

namespace countershade::server {

class EventStream : public std::enable_shared_from_this<EventStream> {
 public:
  EventStream(boost::beast::tcp_stream&& stream, EventSource& source, std::string job_id,
              std::uint64_t after_state_event, std::chrono::seconds heartbeat,
              std::shared_ptr<void> connection_lease = nullptr);
  ~EventStream();
  void run();

 private:
  void start();
  void on_event(const api::JobEvent& event);
  /// The job is finished: end the stream, unless its auto-print is still to be spooled (then
  /// say how it waits, if it does, and end after the auto_print event that says it is spooled).
  void on_finished();
  void finish();
  void on_server_stopping();
  void send(std::string text);
  void write_next();
  void arm_heartbeat();
  void watch_for_close();
  void close();

  boost::beast::tcp_stream stream_;
  EventSource& source_;
  std::string job_id_;
  std::uint64_t last_state_event_;
  std::chrono::seconds heartbeat_;
  boost::asio::steady_timer timer_;
  std::unique_ptr<EventHub::Subscription> subscription_;
  boost::beast::http::response<boost::beast::http::empty_body> header_;
  boost::beast::http::response_serializer<boost::beast::http::empty_body> serializer_;
  std::deque<std::string> pending_;
  bool writing_ = false;
  bool header_written_ = false;
  bool finishing_ = false;          // the terminal event is queued: end after it
  bool waiting_for_print_ = false;  // finished, but its auto-print is not spooled yet
  bool closed_ = false;
  char sink_[256];
  std::shared_ptr<void> connection_lease_;  // counts this connection against max_connections
};

}  // namespace countershade::server
