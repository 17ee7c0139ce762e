#pragma once
// A connection of its own that only listens (LISTEN/NOTIFY): wait() blocks on the
// connection's socket until a notification arrives on one of its channels, the timeout
// passes, or another thread calls wake(). Used by the worker loop to start a queued job at
// once and by every node to learn of job events written elsewhere.
//
// NOTIFY is not a queue: a notification sent while the connection was down is lost. A lost
// connection is reconnected (and LISTEN sent again) by the next wait(); callers therefore keep
// a slow poll beside it.

#include <chrono>
#include <string>
#include <vector>

#include "server/storage/pg_connection.h"

namespace countershade::pg {

class Listener {
 public:
  /// Connects and listens on the channels (plain lower-case identifiers); throws PgError.
  Listener(const std::string& conninfo, std::vector<std::string> channels);
  ~Listener();
  Listener(const Listener&) = delete;
  Listener& operator=(const Listener&) = delete;

  /// The notifications received, oldest first; empty after the timeout or a wake(). Throws
  /// PgError (class 08) when the connection is lost or cannot be made again; the next call
  /// tries again.
  std::vector<Notification> wait(std::chrono::milliseconds timeout);
  /// Ends a wait() in progress (or the next one) early; any thread, never blocks.
  void wake();

 private:
  void listen();

  std::vector<std::string> channels_;
  Connection connection_;
  bool listening_ = false;
  int wake_read_ = -1;  // a self-pipe: wake() writes a byte, wait() polls for it
  int wake_write_ = -1;
};

}  // namespace countershade::pg
