#pragma once
// Keep-alive connections waiting for their next request, oldest first. A server at
// max_connections closes the oldest of them for a new client rather than refusing the client:
// an idle keep-alive connection costs its client only a reconnect (clients must expect one to
// close between requests), a refused client gets nothing. Connections that are receiving a
// request, answering, streaming events or still waiting for their first request are not here.
// Thread-safe.

#include <cstdint>
#include <functional>
#include <map>
#include <mutex>

namespace countershade::server {

class IdleConnections {
 public:
  /// close() must close the connection on its own strand, and may run on any thread.
  using Close = std::function<void()>;
  /// The connection is idle from now on; returns the ticket that removes it, or 0 when the
  /// server is draining (the connection is to close now instead of waiting).
  std::uint64_t add(Close close);
  /// The connection is idle no more (a request began, or it closed).
  void remove(std::uint64_t ticket);
  /// Closes the connection idle longest; false when none is.
  bool close_oldest();
  /// The server is stopping: closes every idle connection, and refuses new ones.
  void drain();

 private:
  std::mutex mutex_;
  std::uint64_t next_ticket_ = 1;
  std::map<std::uint64_t, Close> idle_;  // tickets rise: the first is the oldest
  bool draining_ = false;
};

}  // namespace countershade::server
