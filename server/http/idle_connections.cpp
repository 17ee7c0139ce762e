#include "server/http/idle_connections.h"

#include <algorithm>
#include <utility>

namespace countershade::server {

std::uint64_t IdleConnections::stamp() {
  return next_stamp_.fetch_add(1);
}

std::uint64_t IdleConnections::add(Close close, Kind kind, std::uint64_t since) {
  const auto ticket = since != 0 ? since : stamp();
  std::lock_guard lock(mutex_);
  if (draining_) return 0;
  idle_.emplace(ticket, Entry{std::move(close), kind});
  return ticket;
}

void IdleConnections::remove(std::uint64_t ticket) {
  std::lock_guard lock(mutex_);
  idle_.erase(ticket);
}

bool IdleConnections::close_oldest() {
  Close close;
  std::uint64_t ticket = 0;
  {
    std::lock_guard lock(mutex_);
    const auto oldest = std::find_if(idle_.begin(), idle_.end(), [](const auto& entry) {
      return entry.second.kind == Kind::between_requests;
    });
    if (oldest == idle_.end()) return false;
    ticket = oldest->first;
    close = std::move(oldest->second.close);
    idle_.erase(oldest);
  }
  // Outside the lock: the connection's strand may be removing itself meanwhile.
  close(ticket);
  return true;
}

void IdleConnections::drain() {
  std::map<std::uint64_t, Entry> closing;
  {
    std::lock_guard lock(mutex_);
    draining_ = true;
    closing.swap(idle_);
  }
  for (auto& [ticket, entry] : closing) entry.close(ticket);
}

std::size_t IdleConnections::count(Kind kind) const {
  std::lock_guard lock(mutex_);
  return static_cast<std::size_t>(std::count_if(
      idle_.begin(), idle_.end(), [kind](const auto& entry) { return entry.second.kind == kind; }));
}

}  // namespace countershade::server
