#include "server/http/listener.h"

#include <boost/asio/post.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core/bind_handler.hpp>

#include "server/http/http_session.h"
#include "server/log.h"

namespace countershade::server {

namespace net = boost::asio;

Listener::Listener(net::io_context& ioc, const net::ip::tcp::endpoint& endpoint,
                   const SessionContext& context)
    : ioc_(ioc),
      acceptor_(net::make_strand(ioc)),
      backoff_(acceptor_.get_executor()),
      context_(context) {
  acceptor_.open(endpoint.protocol());
  acceptor_.set_option(net::socket_base::reuse_address(true));
  acceptor_.bind(endpoint);
  acceptor_.listen(net::socket_base::max_listen_connections);
}

void Listener::run() {
  net::post(acceptor_.get_executor(), [self = shared_from_this()] { self->accept(); });
}

void Listener::stop() {
  net::post(acceptor_.get_executor(), [self = shared_from_this()] {
    boost::beast::error_code ignored;
    self->acceptor_.close(ignored);
    self->backoff_.cancel();
  });
}

void Listener::accept() {
  // Each connection gets its own strand.
  acceptor_.async_accept(net::make_strand(ioc_), boost::beast::bind_front_handler(
                                                     &Listener::on_accept, shared_from_this()));
}

void Listener::on_accept(boost::beast::error_code ec, net::ip::tcp::socket socket) {
  if (!acceptor_.is_open()) return;
  if (ec) {
    log_line("warning", "accept: " + ec.message());
    if (ec == net::error::no_descriptors ||
        ec == boost::system::errc::too_many_files_open_in_system) {
      backoff_.expires_after(std::chrono::milliseconds(100));
      backoff_.async_wait([self = shared_from_this()](boost::beast::error_code wait_ec) {
        if (!wait_ec) self->accept();
      });
      return;
    }
  } else {
    boost::beast::error_code ignored;
    socket.set_option(net::ip::tcp::no_delay(true), ignored);
    auto lease = lease_connection(false);
    // At the limit, the connection idle longest makes room: its client reconnects when it next
    // needs to, this one is served now. Until it has closed, one more than the limit are open.
    if (!lease && context_.idle.close_oldest()) lease = lease_connection(true);
    std::make_shared<HttpSession>(std::move(socket), context_, std::move(lease))->run();
  }
  accept();
}

std::shared_ptr<void> Listener::lease_connection(bool over_limit) {
  // Only this strand takes leases; sessions on other threads give them back.
  if (open_->fetch_add(1) >= context_.config.max_connections && !over_limit) {
    open_->fetch_sub(1);
    return nullptr;
  }
  auto count = open_;
  return std::shared_ptr<void>(count.get(), [count](void*) { count->fetch_sub(1); });
}

}  // namespace countershade::server
