#pragma once
// Live fan-out of job events to Server-Sent Event streams. Listeners are called on the
// publishing thread (a worker), so they only hand the event over (net::post) and return.
// History is not kept here: state events are in the store, progress is live only.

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

  std::unique_ptr<Subscription> subscribe(const std::string& job_id, Listener listener);
  void publish(const api::JobEvent& event);
  std::size_t listener_count() const;

 private:
  mutable std::mutex mutex_;
  std::uint64_t next_key_ = 1;
  std::map<std::string, std::map<std::uint64_t, Listener>> listeners_;
};

}  // namespace countershade::server
