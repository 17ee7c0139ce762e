#include "server/jobs/store_event_relay.h"

#include <chrono>

#include "server/jobs/pg_job_store.h"
#include "server/log.h"

namespace countershade::server {
namespace {

// How long one wait lasts; a stop wakes it at once, so this only bounds a lost connection's
// retry pace.
constexpr std::chrono::milliseconds kWait{2'000};

}  // namespace

StoreEventRelay::StoreEventRelay(const std::string& url,
                                 std::function<void(const pg::Notification&)> on_notification,
                                 std::vector<std::string> channels)
    : on_notification_(std::move(on_notification)),
      listener_(url, channels.empty() ? std::vector<std::string>{std::string(kEventsChannel),
                                                                 std::string(kProgressChannel)}
                                      : std::move(channels)),
      thread_([this](const std::stop_token& stop) { loop(stop); }) {}

StoreEventRelay::~StoreEventRelay() {
  stop();
}

void StoreEventRelay::stop() {
  if (!thread_.joinable()) return;
  thread_.request_stop();
  listener_.wake();
  thread_.join();
}

void StoreEventRelay::loop(const std::stop_token& stop) {
  int failures = 0;
  while (!stop.stop_requested()) {
    try {
      for (const auto& notification : listener_.wait(kWait)) on_notification_(notification);
      failures = 0;
    } catch (const std::exception& e) {
      if (failures++ % 30 == 0) log_line("warning", std::string("event relay: ") + e.what());
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
  }
}

}  // namespace countershade::server
