#pragma once
// Keep-alive connections waiting for their next request, oldest first. A server at
// max_connections closes the oldest of them for a new client rather than refusing the client:
// an idle keep-alive connection costs its client only a reconnect (clients must expect one to
// close between requests), a refused client gets nothing. A new connection that has not sent a
// byte yet is here too, as silent: a drain closes it at once instead of waiting for its header
// timeout, but it is never closed for room (a flood of new connections must not push each
// other out; the newest gets 503 instead). Connections that are receiving a request,
// answering or streaming events are not here. Thread-safe.

#include <cstdint>
#include <functional>
#include <map>
#include <mutex>

namespace countershade::server {

class IdleConnections {
 public:
  /// close() must close the connection on its own strand, and may run on any thread.
  using Close = std::function<void()>;
  enum class Kind {
    between_requests,  // a keep-alive connection waiting for its next request
    silent,            // a new connection waiting for the first byte of its first request
  };
  /// The connection is idle from now on; returns the ticket that removes it, or 0 when the
  /// server is draining (the connection is to close now instead of waiting).
  std::uint64_t add(Close close, Kind kind = Kind::between_requests);
  /// The connection is idle no more (a request began, or it closed).
  void remove(std::uint64_t ticket);
  /// Closes the keep-alive connection idle longest between requests; false when none is.
  bool close_oldest();
  /// The server is stopping: closes every idle and silent connection, and refuses new ones.
  void drain();

 private:
  std::mutex mutex_;
  std::uint64_t next_ticket_ = 1;
  struct Entry {
    Close close;
    Kind kind;
  };
  std::map<std::uint64_t, Entry> idle_;  // tickets rise: the first is the oldest
  bool draining_ = false;
};

}  // namespace countershade::server
