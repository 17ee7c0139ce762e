#include "cli/signal_cancellation.h"

#include <pthread.h>

#include <cstdio>

namespace countershade::cli {
namespace {

sigset_t cancel_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGUSR1);  // private wake-up used by the destructor
  return set;
}

}  // namespace

SignalCancellation::SignalCancellation() {
  const sigset_t set = cancel_signals();
  // Block before any worker thread exists, so every thread inherits the mask.
  pthread_sigmask(SIG_BLOCK, &set, &old_mask_);
  waiter_ = std::thread([this, set] {
    int signal = 0;
    while (sigwait(&set, &signal) == 0) {
      if (signal == SIGUSR1) return;
      std::fprintf(stderr, "\ncountershade: %s received, cancelling...\n",
                   signal == SIGINT ? "SIGINT" : "SIGTERM");
      source_.request_stop();
    }
  });
}

SignalCancellation::~SignalCancellation() {
  pthread_kill(waiter_.native_handle(), SIGUSR1);
  waiter_.join();
  pthread_sigmask(SIG_SETMASK, &old_mask_, nullptr);
}

}  // namespace countershade::cli
