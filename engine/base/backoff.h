#pragma once
// Exponential backoff: how long to wait before the next attempt of something that failed and
// may work later (a print the spool refused, a printer that was offline). One schedule for the
// spooler's sends and the server's auto-print retries, so both read the same in the docs.

#include <chrono>

namespace countershade {

struct Backoff {
  std::chrono::milliseconds initial{5'000};  // the wait after the first failed attempt
  std::chrono::milliseconds max{600'000};    // no wait is longer than this
  double factor = 2.0;                       // each further failure multiplies the wait by this
};

/// The wait after `failed_attempts` failures (1 = after the first): initial * factor^(n - 1),
/// never more than max (nor less than 0), whatever n; n <= 1 gives initial (capped at max).
/// With 5 s doubling to 10 min: 5, 10, 20, 40, 80, 160, 320, then 600 s from the 8th failure.
std::chrono::milliseconds backoff_delay(const Backoff& backoff, int failed_attempts);

}  // namespace countershade
