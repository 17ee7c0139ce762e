#include "server/jobs/job_queue.h"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <exception>

#include "server/log.h"

namespace countershade::server {

JobQueue::Reservation::~Reservation() {
  if (queue_ != nullptr) queue_->release_reservation();
}

JobQueue::JobQueue(std::size_t capacity, int workers, Work work, int worker_nice)
    : capacity_(capacity), work_(std::move(work)) {
  for (int i = 0; i < workers; ++i) {
    workers_.emplace_back([this, worker_nice] { worker_loop(worker_nice); });
  }
}

JobQueue::~JobQueue() {
  stop();
}

std::optional<JobQueue::Reservation> JobQueue::try_reserve() {
  std::lock_guard lock(mutex_);
  if (stopping_ || queue_.size() + reserved_ >= capacity_) return std::nullopt;
  ++reserved_;
  return Reservation(this);
}

void JobQueue::release_reservation() {
  std::lock_guard lock(mutex_);
  --reserved_;
}

void JobQueue::submit(Reservation reservation, std::string job_id) {
  {
    std::lock_guard lock(mutex_);
    // The reserved slot becomes the queued entry.
    reservation.queue_ = nullptr;
    --reserved_;
    queue_.push_back(std::move(job_id));
  }
  wake_.notify_one();
}

void JobQueue::submit_recovered(std::string job_id) {
  {
    std::lock_guard lock(mutex_);
    queue_.push_back(std::move(job_id));
  }
  wake_.notify_one();
}

bool JobQueue::remove_queued(const std::string& job_id) {
  std::lock_guard lock(mutex_);
  const auto it = std::find(queue_.begin(), queue_.end(), job_id);
  if (it == queue_.end()) return false;
  queue_.erase(it);
  return true;
}

bool JobQueue::request_stop(const std::string& job_id) {
  std::lock_guard lock(mutex_);
  const auto it = running_.find(job_id);
  if (it == running_.end()) return false;
  it->second.request_stop();
  return true;
}

std::optional<std::size_t> JobQueue::position(const std::string& job_id) const {
  std::lock_guard lock(mutex_);
  const auto it = std::find(queue_.begin(), queue_.end(), job_id);
  if (it == queue_.end()) return std::nullopt;
  return static_cast<std::size_t>(it - queue_.begin());
}

std::size_t JobQueue::depth() const {
  std::lock_guard lock(mutex_);
  return queue_.size();
}

std::size_t JobQueue::running() const {
  std::lock_guard lock(mutex_);
  return running_.size();
}

bool JobQueue::stopping() const {
  std::lock_guard lock(mutex_);
  return stopping_;
}

void JobQueue::stop() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
    for (auto& [id, source] : running_) source.request_stop();
  }
  wake_.notify_all();
  for (auto& worker : workers_) {
    if (worker.joinable()) worker.join();
  }
}

void JobQueue::worker_loop(int nice) {
  // Linux: the nice value is per thread; best effort (raising it never needs privileges).
  if (nice != 0 && setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), nice) != 0) {
    log_line("warning", "worker: cannot set nice value " + std::to_string(nice));
  }
  for (;;) {
    std::string job_id;
    std::stop_token token;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      job_id = std::move(queue_.front());
      queue_.pop_front();
      token = running_[job_id].get_token();
    }
    try {
      work_(job_id, token);
    } catch (const std::exception& e) {
      log_line("error", "job " + job_id + ": worker caught: " + e.what());
    } catch (...) {
      log_line("error", "job " + job_id + ": worker caught an unknown exception");
    }
    std::lock_guard lock(mutex_);
    running_.erase(job_id);
  }
}

}  // namespace countershade::server
