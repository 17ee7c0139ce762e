#include "server/http/idle_connections.h"

#include <utility>

namespace countershade::server {

std::uint64_t IdleConnections::add(Close close) {
  std::lock_guard lock(mutex_);
  if (draining_) return 0;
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

void IdleConnections::drain() {
  std::map<std::uint64_t, Close> closing;
  {
    std::lock_guard lock(mutex_);
    draining_ = true;
    closing.swap(idle_);
  }
  for (auto& [ticket, close] : closing) close();
}

}  // namespace countershade::server
