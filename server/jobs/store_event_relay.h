#pragma once
// Job events written by other nodes of a shared PostgreSQL store, brought to this node's
// event streams: every appended state event is NOTIFYed on kEventsChannel with its job's id,
// and the running worker sends its progress events on kProgressChannel (pg_job_store.h). This
// relay hands each notification to `on_notification`, on its own thread, so that the job
// service can read the new rows and publish them. A stream opened on an API node therefore
// follows a job whatever node runs it.
//
// Limit: NOTIFY is not a queue. While the listener's connection is down, notifications are
// lost; after it is back, the next event of a job brings its stream up to date (a stream
// resends nothing twice: it skips ids it has sent).

#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "server/storage/pg_listener.h"

namespace countershade::server {

class StoreEventRelay {
 public:
  /// Connects and listens (throws pg::PgError when the store cannot be reached), then calls
  /// `on_notification` on its thread until stopped. The callback's exceptions are logged.
  /// Channels: the job events' and progress' (pg_job_store.h) unless others are named (the
  /// builds' events, pg_build_store.h).
  StoreEventRelay(const std::string& url,
                  std::function<void(const pg::Notification& notification)> on_notification,
                  std::vector<std::string> channels = {});
  ~StoreEventRelay();
  StoreEventRelay(const StoreEventRelay&) = delete;
  StoreEventRelay& operator=(const StoreEventRelay&) = delete;

  void stop();

 private:
  void loop(const std::stop_token& stop);

  std::function<void(const pg::Notification&)> on_notification_;
  pg::Listener listener_;
  std::jthread thread_;  // last: it uses the listener
};

}  // namespace countershade::server
