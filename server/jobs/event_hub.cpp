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
                                                            Listener listener) {
  std::lock_guard lock(mutex_);
  const auto key = next_key_++;
  listeners_[job_id][key] = std::move(listener);
  return std::make_unique<Subscription>(this, job_id, key);
}

void EventHub::publish(const api::JobEvent& event) {
  // Copies, so a listener may unsubscribe (or a stream close) while being called.
  std::vector<Listener> targets;
  {
    std::lock_guard lock(mutex_);
    const auto it = listeners_.find(event.job_id);
    if (it == listeners_.end()) return;
    for (const auto& [key, listener] : it->second) targets.push_back(listener);
  }
  for (const auto& listener : targets) listener(event);
}

std::size_t EventHub::listener_count() const {
  std::lock_guard lock(mutex_);
  std::size_t count = 0;
  for (const auto& [id, listeners] : listeners_) count += listeners.size();
  return count;
}

}  // namespace countershade::server
