#pragma once
// A fixed set of threads that run posted tasks in the order posted. join() lets the threads
// finish what was posted, then ends them; a task posted after join() is dropped. A task's
// exception ends that task only: no exception escapes a thread.

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace countershade::server {

class TaskPool {
 public:
  explicit TaskPool(std::size_t threads);
  ~TaskPool();
  TaskPool(const TaskPool&) = delete;
  TaskPool& operator=(const TaskPool&) = delete;

  void post(std::function<void()> task);
  /// Waits for the posted tasks and the threads. Idempotent.
  void join();

 private:
  void work();

  std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<std::function<void()>> tasks_;
  bool joining_ = false;
  std::vector<std::thread> threads_;  // last: they use everything above
};

}  // namespace countershade::server
