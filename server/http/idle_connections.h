#pragma once
// Keep-alive connections waiting for their next request, oldest first. A server at
// max_connections closes the oldest of them for a new client rather than refusing the client:
// an idle keep-alive connection costs its client only a reconnect (clients must expect one to
// close between requests), a refused client gets nothing. A new connection that has not sent a
// byte yet is here too, as silent: a drain closes it at once instead of waiting for its header
// timeout, but it is never closed for room (a flood of new connections must not push each
// other out; the newest gets 503 instead). Connections that are receiving a request,
// answering or streaming events are not here. Thread-safe.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>

namespace countershade::server {

class IdleConnections {
 public:
  /// close(ticket) must close the connection on its own strand, and only if it is still idle
  /// under that ticket: between the choice and the close it may have begun a request, been
  /// answered and become idle anew, under a newer ticket. It may run on any thread.
  using Close = std::function<void(std::uint64_t ticket)>;
  enum class Kind {
    between_requests,  // a keep-alive connection waiting for its next request
    silent,            // a new connection waiting for the first byte of its first request
  };
  /// A place in the order of idleness, for a connection about to send the last bytes of an
  /// answer: taken before they go out, it orders connections by when their answers were sent,
  /// not by when each one's completion handler happens to run (a client may read its answer,
  /// and another client be answered, before that). Each stamp is added at most once.
  std::uint64_t stamp();
  /// The connection is idle from now on, or since `since` (a stamp(); 0 for now); returns the
  /// ticket that removes it, or 0 when the server is draining (the connection is to close now
  /// instead of waiting).
  std::uint64_t add(Close close, Kind kind = Kind::between_requests, std::uint64_t since = 0);
  /// The connection is idle no more (a request began, or it closed).
  void remove(std::uint64_t ticket);
  /// Closes the keep-alive connection idle longest between requests; false when none is.
  bool close_oldest();
  /// The server is stopping: closes every idle and silent connection, and refuses new ones.
  void drain();
  /// How many connections of that kind are listed now.
  std::size_t count(Kind kind) const;

 private:
  mutable std::mutex mutex_;
  std::atomic<std::uint64_t> next_stamp_ = 1;
  struct Entry {
    Close close;
    Kind kind;
  };
  std::map<std::uint64_t, Entry> idle_;  // keyed by stamp: the first is the oldest
  bool draining_ = false;
};

}  // namespace countershade::server
