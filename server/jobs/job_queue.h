#pragma once
// A bounded FIFO of job ids and a pool of worker threads, separate from the I/O threads.
// Contract: capacity counts queued jobs plus reservations (a slot is reserved from an upload's
// headers, before its body is read, so a full queue answers 503 at once); try_reserve refuses
// when full or stopping; stop() stops the running jobs through their stop tokens and waits
// for the workers. Jobs left queued stay in the store for the next start. Every worker
// catches everything: no exception escapes a thread.

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <stop_token>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace countershade::server {

class JobQueue {
 public:
  /// Runs one job; called on a worker thread.
  using Work = std::function<void(const std::string& job_id, std::stop_token stop)>;

  /// A reserved slot, given back when destroyed without being submitted.
  class Reservation {
   public:
    Reservation(Reservation&& other) noexcept : queue_(std::exchange(other.queue_, nullptr)) {}
    Reservation& operator=(Reservation&&) = delete;
    ~Reservation();

   private:
    friend class JobQueue;
    explicit Reservation(JobQueue* queue) : queue_(queue) {}
    JobQueue* queue_;
  };

  /// Workers run at the given nice value (threads they start inherit it), so that a job's
  /// compute yields the CPU to the I/O threads serving status calls.
  JobQueue(std::size_t capacity, int workers, Work work, int worker_nice = 0);
  ~JobQueue();
  JobQueue(const JobQueue&) = delete;
  JobQueue& operator=(const JobQueue&) = delete;

  std::optional<Reservation> try_reserve();
  void submit(Reservation reservation, std::string job_id);
  /// Jobs accepted before a restart: queued whatever the capacity.
  void submit_recovered(std::string job_id);
  /// Removes a queued job; false when it is not queued (running, done or unknown).
  bool remove_queued(const std::string& job_id);
  /// Requests the stop of a running job; false when it is not running.
  bool request_stop(const std::string& job_id);
  /// 0 = next to run.
  std::optional<std::size_t> position(const std::string& job_id) const;
  std::size_t depth() const;
  std::size_t running() const;

  /// Refuses new work, stops running jobs, waits for the workers. Idempotent.
  void stop();
  bool stopping() const;

 private:
  void worker_loop(int nice);
  void release_reservation();

  const std::size_t capacity_;
  Work work_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::string> queue_;
  std::size_t reserved_ = 0;
  std::map<std::string, std::stop_source> running_;
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace countershade::server
