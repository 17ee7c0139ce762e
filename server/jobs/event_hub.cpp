#include "server/jobs/event_hub.h"

#include <vector>

namespace countershade::server {

EventHub::Subscription::~Subscription() {
  std::lock_guard lock(hub_->mutex_);
  const auto it = hub_->listeners_.find(job_id_);
  if (it == hub_->listeners_.end()) return;
  it->second.erase(key_);
  if (it->second.empty()) hub_->listeners_.erase(it);
}

std::unique_ptr<EventHub::Subscription> EventHub::subscribe(const std::string& job_id,
                                                            Listener listener,
                                                            const StopListener& on_stop) {
  bool stopped = false;
  std::unique_ptr<Subscription> subscription;
  {
    std::lock_guard lock(mutex_);
    const auto key = next_key_++;
    stopped = stopped_;
    listeners_[job_id][key] = {std::move(listener), on_stop};
    subscription = std::make_unique<Subscription>(this, job_id, key);
  }
  if (stopped && on_stop) on_stop();
  return subscription;
}

void EventHub::stop() {
  std::vector<StopListener> targets;
  {
    std::lock_guard lock(mutex_);
    stopped_ = true;
    for (const auto& [id, subscribers] : listeners_) {
      for (const auto& [key, subscriber] : subscribers) {
        if (subscriber.on_stop) targets.push_back(subscriber.on_stop);
      }
    }
  }
  for (const auto& on_stop : targets) on_stop();
}

void EventHub::publish(const api::JobEvent& event) {
  // Copies, so a listener may unsubscribe (or a stream close) while being called.
  std::vector<Listener> targets;
  {
    std::lock_guard lock(mutex_);
    const auto it = listeners_.find(event.job_id);
    if (it == listeners_.end()) return;
    for (const auto& [key, subscriber] : it->second) targets.push_back(subscriber.listener);
  }
  for (const auto& listener : targets) listener(event);
}

std::size_t EventHub::listener_count() const {
  std::lock_guard lock(mutex_);
  std::size_t count = 0;
  for (const auto& [id, listeners] : listeners_) count += listeners.size();
  return count;
}

bool EventHub::has_listeners(const std::string& job_id) const {
  std::lock_guard lock(mutex_);
  const auto it = listeners_.find(job_id);
  return it != listeners_.end() && !it->second.empty();
}

}  // namespace countershade::server
