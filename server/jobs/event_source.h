#pragma once
// What an event stream (server/http/event_stream.h) reads from: the live events of one job or
// build, its stored state events, and whether it has finished. The job service and the build
// service are sources; both publish on the same hub (job and build ids never collide: both are
// 128 random bits).

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "api/job_event.h"
#include "server/jobs/event_hub.h"

namespace countershade::server {

class EventSource {
 public:
  virtual ~EventSource() = default;
  virtual EventHub& events() = 0;
  /// Stored state events with an id above `after`, oldest first.
  virtual std::vector<api::JobEvent> events_after(const std::string& id, std::uint64_t after) = 0;
  /// nullopt when unknown; true when no state event will follow.
  virtual std::optional<bool> finished(const std::string& id) = 0;
  /// Finished, but a print it asked for is not spooled yet: auto_print events will follow.
  virtual bool auto_print_pending(const std::string& /*id*/) { return false; }
  virtual std::optional<api::JobEvent> auto_print_wait_event(const std::string& /*id*/) {
    return std::nullopt;
  }
};

}  // namespace countershade::server
