#pragma once
// A plain POSIX TCP connection to the test server for the attacks a well-behaved client
// cannot make: bytes trickled one at a time, headers that never end, pipelined requests
// with extra bytes, connections left open. Every call has a deadline.

#include <chrono>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "support/http_client.h"

namespace countershade::testing {

class RawConnection {
 public:
  /// Connects to 127.0.0.1:port; throws std::system_error when it cannot. A receive buffer
  /// size (SO_RCVBUF, bytes; 0 = the system's) makes a slow reader's window small.
  explicit RawConnection(std::uint16_t port, int receive_buffer_bytes = 0);
  ~RawConnection();
  RawConnection(const RawConnection&) = delete;
  RawConnection& operator=(const RawConnection&) = delete;

  /// Sends every byte; false when the server closed or reset the connection first.
  bool send(std::string_view bytes);
  /// Reads until the server closes the connection or the deadline passes.
  struct Received {
    std::string bytes;
    bool closed = false;  // EOF or reset before the deadline
  };
  Received read_until_closed(std::chrono::milliseconds timeout);
  /// As read_until_closed, but at most `bytes_per_second`: a slow client.
  Received read_paced(std::size_t bytes_per_second, std::chrono::milliseconds timeout);
  /// Reads until `count` complete responses have arrived (or close, or the deadline).
  std::vector<HttpResponse> read_responses(std::size_t count, std::chrono::milliseconds timeout);
  /// True when the server has closed the connection (without waiting).
  bool peer_closed();

 private:
  int fd_ = -1;
  std::string pending_;  // read but not yet returned
  bool eof_ = false;
};

/// The complete HTTP responses at the start of `bytes`, in order.
std::vector<HttpResponse> parse_responses(std::string_view bytes);

}  // namespace countershade::testing
