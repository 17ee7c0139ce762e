#include "server/storage/pg_listener.h"

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>

namespace countershade::pg {

Listener::Listener(const std::string& conninfo, std::vector<std::string> channels)
    : channels_(std::move(channels)), connection_(conninfo) {
  std::array<int, 2> fds{};
  if (pipe2(fds.data(), O_NONBLOCK | O_CLOEXEC) != 0) {
    throw PgError("58000", std::string("pipe2 for the listener's wake-up: ") + std::strerror(errno),
                  "");
  }
  wake_read_ = fds[0];
  wake_write_ = fds[1];
  listen();
}

Listener::~Listener() {
  close(wake_read_);
  close(wake_write_);
}

void Listener::listen() {
  // exec() reconnects a lost connection first; the new session listens on nothing yet.
  for (const auto& channel : channels_) connection_.exec("LISTEN " + channel);
  listening_ = true;
}

void Listener::wake() {
  const char byte = 1;
  // A full pipe already holds a wake-up: nothing is lost by ignoring EAGAIN.
  [[maybe_unused]] const auto written = write(wake_write_, &byte, 1);
}

std::vector<Notification> Listener::wait(std::chrono::milliseconds timeout) {
  try {
    if (!listening_) listen();
    // Notifications may have arrived with an earlier answer: take those before blocking.
    if (auto received = connection_.take_notifications(); !received.empty()) return received;
    std::array<pollfd, 2> fds{pollfd{connection_.socket(), POLLIN, 0},
                              pollfd{wake_read_, POLLIN, 0}};
    const int ready = poll(fds.data(), fds.size(), static_cast<int>(timeout.count()));
    if (ready > 0 && (fds[1].revents & POLLIN) != 0) {
      std::array<char, 64> drain{};
      while (read(wake_read_, drain.data(), drain.size()) > 0) {
      }
    }
    if (ready > 0 && fds[0].revents != 0) return connection_.take_notifications();
    return {};
  } catch (const PgError&) {
    listening_ = false;
    throw;
  }
}

}  // namespace countershade::pg
