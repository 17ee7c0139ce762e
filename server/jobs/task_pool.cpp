#include "server/jobs/task_pool.h"

namespace countershade::server {

TaskPool::TaskPool(std::size_t threads) {
  threads_.reserve(threads);
  for (std::size_t i = 0; i < threads; ++i) threads_.emplace_back([this] { work(); });
}

TaskPool::~TaskPool() {
  join();
}

void TaskPool::post(std::function<void()> task) {
  {
    std::lock_guard lock(mutex_);
    if (joining_) return;
    tasks_.push_back(std::move(task));
  }
  ready_.notify_one();
}

void TaskPool::join() {
  {
    std::lock_guard lock(mutex_);
    joining_ = true;
  }
  ready_.notify_all();
  for (auto& thread : threads_) {
    if (thread.joinable()) thread.join();
  }
}

void TaskPool::work() {
  for (;;) {
    std::function<void()> task;
    {
      std::unique_lock lock(mutex_);
      ready_.wait(lock, [this] { return joining_ || !tasks_.empty(); });
      if (tasks_.empty()) return;  // joining, and nothing left to run
      task = std::move(tasks_.front());
      tasks_.pop_front();
    }
    try {
      task();
    } catch (...) {
      // The task's own failure; the thread serves the next one.
    }
  }
}

}  // namespace countershade::server
