#pragma once
// Turns SIGINT/SIGTERM into a stop request on a std::stop_source. The signals are blocked in
// every thread and received by one waiting thread with sigwait, so nothing unsafe runs in a
// signal handler. Restores the old mask when destroyed.

#include <csignal>
#include <stop_token>
#include <thread>

namespace countershade::cli {

class SignalCancellation {
 public:
  SignalCancellation();
  ~SignalCancellation();
  SignalCancellation(const SignalCancellation&) = delete;
  SignalCancellation& operator=(const SignalCancellation&) = delete;

  std::stop_token token() const { return source_.get_token(); }

 private:
  std::stop_source source_;
  sigset_t old_mask_{};
  std::thread waiter_;
};

}  // namespace countershade::cli
