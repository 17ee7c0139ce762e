#pragma once
// Accepts connections and starts a session on its own strand for each. The accept loop never
// stops on an error: it logs and accepts again, backing off when out of file descriptors.
// Open connections are counted through leases their sessions hold; at max_connections the
// keep-alive connection idle longest is closed to make room (server/http/idle_connections.h),
// and only when none is idle is a connection accepted (so the backlog does not fill) only to
// be answered 503.

#include <atomic>
#include <cstddef>
#include <memory>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core/error.hpp>

#include "server/http/session_context.h"

namespace countershade::server {

class Listener : public std::enable_shared_from_this<Listener> {
 public:
  /// Binds and listens; throws boost::system::system_error when the address is unusable.
  Listener(boost::asio::io_context& ioc, const boost::asio::ip::tcp::endpoint& endpoint,
           const SessionContext& context);
  void run();
  /// Stops accepting (from any thread).
  void stop();
  boost::asio::ip::tcp::endpoint local_endpoint() const { return acceptor_.local_endpoint(); }
  std::size_t open_connections() const { return *open_; }

 private:
  void accept();
  void on_accept(boost::beast::error_code ec, boost::asio::ip::tcp::socket socket);
  /// A lease on one connection slot, released when the last holder drops it; nullptr when
  /// max_connections are open, unless over_limit (an idle connection is closing for it).
  std::shared_ptr<void> lease_connection(bool over_limit);

  boost::asio::io_context& ioc_;
  boost::asio::ip::tcp::acceptor acceptor_;
  boost::asio::steady_timer backoff_;
  const SessionContext& context_;
  std::shared_ptr<std::atomic<std::size_t>> open_ = std::make_shared<std::atomic<std::size_t>>(0);
};

}  // namespace countershade::server
