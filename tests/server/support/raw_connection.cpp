#include "support/raw_connection.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <system_error>
#include <thread>

#include <boost/asio/buffer.hpp>
#include <boost/beast/http.hpp>

namespace countershade::testing {
namespace {

namespace http = boost::beast::http;
using Clock = std::chrono::steady_clock;

int milliseconds_left(Clock::time_point deadline) {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
  return left.count() > 0 ? static_cast<int>(left.count()) : 0;
}

}  // namespace

RawConnection::RawConnection(std::uint16_t port, int receive_buffer_bytes) {
  fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw std::system_error(errno, std::generic_category(), "socket");
  // Before connect, so that the window the server sees is small from the start.
  if (receive_buffer_bytes > 0) {
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &receive_buffer_bytes, sizeof receive_buffer_bytes);
  }
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(port);
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
    const int error = errno;
    ::close(fd_);
    throw std::system_error(error, std::generic_category(), "connect");
  }
}

RawConnection::~RawConnection() {
  if (fd_ >= 0) ::close(fd_);
}

bool RawConnection::send(std::string_view bytes) {
  while (!bytes.empty()) {
    const auto sent = ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL);
    if (sent < 0) {
      if (errno == EINTR) continue;
      return false;  // EPIPE or ECONNRESET: the server has closed
    }
    bytes.remove_prefix(static_cast<std::size_t>(sent));
  }
  return true;
}

RawConnection::Received RawConnection::read_until_closed(std::chrono::milliseconds timeout) {
  return read_paced(0, timeout);
}

RawConnection::Received RawConnection::read_paced(std::size_t bytes_per_second,
                                                  std::chrono::milliseconds timeout) {
  const auto start = Clock::now();
  const auto deadline = start + timeout;
  Received received;
  received.bytes = std::move(pending_);
  pending_.clear();
  char chunk[16 * 1024];
  while (!eof_) {
    pollfd waiting{fd_, POLLIN, 0};
    const int ready = ::poll(&waiting, 1, milliseconds_left(deadline));
    if (ready < 0 && errno == EINTR) continue;
    if (ready <= 0) break;  // the deadline
    const auto got = ::recv(fd_, chunk, sizeof chunk, 0);
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) {
      eof_ = true;  // EOF, or a reset
      break;
    }
    received.bytes.append(chunk, static_cast<std::size_t>(got));
    if (bytes_per_second > 0) {
      // Sleep until the bytes read so far are due at this pace.
      const auto due = std::chrono::duration<double>(static_cast<double>(received.bytes.size()) /
                                                     static_cast<double>(bytes_per_second));
      std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(due));
    }
  }
  received.closed = eof_;
  return received;
}

std::vector<HttpResponse> RawConnection::read_responses(std::size_t count,
                                                        std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  char chunk[16 * 1024];
  while (parse_responses(pending_).size() < count && !eof_) {
    pollfd waiting{fd_, POLLIN, 0};
    const int ready = ::poll(&waiting, 1, milliseconds_left(deadline));
    if (ready < 0 && errno == EINTR) continue;
    if (ready <= 0) break;
    const auto got = ::recv(fd_, chunk, sizeof chunk, 0);
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) {
      eof_ = true;
      break;
    }
    pending_.append(chunk, static_cast<std::size_t>(got));
  }
  return parse_responses(pending_);
}

bool RawConnection::peer_closed() {
  if (eof_) return true;
  char byte;
  const auto got = ::recv(fd_, &byte, 1, MSG_PEEK | MSG_DONTWAIT);
  if (got == 0 || (got < 0 && errno != EAGAIN && errno != EWOULDBLOCK)) eof_ = true;
  return eof_;
}

std::vector<HttpResponse> parse_responses(std::string_view bytes) {
  std::vector<HttpResponse> responses;
  while (!bytes.empty()) {
    http::response_parser<http::string_body> parser;
    parser.eager(true);
    parser.body_limit(1ull << 32);
    boost::beast::error_code ec;
    std::size_t used = 0;
    while (!parser.is_done()) {
      const auto n = parser.put(boost::asio::buffer(bytes.data() + used, bytes.size() - used), ec);
      used += n;
      if (ec || n == 0) break;
    }
    if (!parser.is_done()) break;
    HttpResponse response;
    response.status = parser.get().result_int();
    for (const auto& field : parser.get()) {
      std::string name(field.name_string());
      for (auto& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      response.headers[name] = std::string(field.value());
    }
    response.body = parser.get().body();
    responses.push_back(std::move(response));
    bytes.remove_prefix(used);
  }
  return responses;
}

}  // namespace countershade::testing
