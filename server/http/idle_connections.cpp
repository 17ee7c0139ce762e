#include "server/http/idle_connections.h"

#include <utility>

namespace countershade::server {

std::uint64_t IdleConnections::add(Close close) {
  std::lock_guard lock(mutex_);
  const auto ticket = next_ticket_++;
  idle_.emplace(ticket, std::move(close));
  return ticket;
}

void IdleConnections::remove(std::uint64_t ticket) {
  std::lock_guard lock(mutex_);
  idle_.erase(ticket);
}

bool IdleConnections::close_oldest() {
  Close close;
  {
    std::lock_guard lock(mutex_);
    if (idle_.empty()) return false;
    close = std::move(idle_.begin()->second);
    idle_.erase(idle_.begin());
  }
  // Outside the lock: the connection's strand may be removing itself meanwhile.
  close();
  return true;
}

}  // namespace countershade::server
