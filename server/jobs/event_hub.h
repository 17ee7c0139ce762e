#pragma once
// Live fan-out of job events to Server-Sent Event streams. Listeners are called on the
// publishing thread (a worker), so they only hand the event over (net::post) and return.
// History is not kept here: state events are in the store, progress is live only. When the
// server stops, stop() tells every stream to end (and a stream that subscribes later at once).

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "api/job_event.h"

namespace countershade::server {

class EventHub {
 public:
  using Listener = std::function<void(const api::JobEvent&)>;
  /// Called once when the server stops; like a Listener it only hands over and returns.
  using StopListener = std::function<void()>;

  /// Unsubscribes when destroyed.
  class Subscription {
   public:
    Subscription(EventHub* hub, std::string job_id, std::uint64_t key)
        : hub_(hub), job_id_(std::move(job_id)), key_(key) {}
    ~Subscription();
    Subscription(const Subscription&) = delete;
    Subscription& operator=(const Subscription&) = delete;

   private:
    EventHub* hub_;
    std::string job_id_;
    std::uint64_t key_;
  };

  std::unique_ptr<Subscription> subscribe(const std::string& job_id, Listener listener,
                                          const StopListener& on_stop = {});
  void publish(const api::JobEvent& event);
  /// Calls every subscription's on_stop, and from now on a new subscription's at once.
  void stop();
  std::size_t listener_count() const;
  /// Some stream follows the job now.
  bool has_listeners(const std::string& job_id) const;

 private:
  mutable std::mutex mutex_;
  std::uint64_t next_key_ = 1;
  struct Subscriber {
    Listener listener;
    StopListener on_stop;
  };
  std::map<std::string, std::map<std::uint64_t, Subscriber>> listeners_;
  bool stopped_ = false;
};

}  // namespace countershade::server
