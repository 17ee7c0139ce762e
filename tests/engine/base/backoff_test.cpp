// The backoff schedule against known answers: the auto-print default (5 s doubling to 10 min),
// the spooler's (2 s to 5 min), the edges (first attempt, huge attempt counts, a cap below the
// first wait) and a factor other than 2.
#include <gtest/gtest.h>

#include <climits>
#include <vector>

#include "engine/base/backoff.h"

namespace countershade {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

TEST(Backoff, FiveSecondsDoublingToTenMinutes) {
  const Backoff backoff{seconds(5), seconds(600), 2.0};
  const std::vector<seconds> expected = {seconds(5),   seconds(10),  seconds(20),
                                         seconds(40),  seconds(80),  seconds(160),
                                         seconds(320), seconds(600), seconds(600)};
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(backoff_delay(backoff, static_cast<int>(i) + 1), expected[i]) << "failure " << i + 1;
  }
}

TEST(Backoff, TheSpoolersScheduleIsUnchanged) {
  // 2 s doubling to 5 min, as SpoolerOptions had before the schedule moved here.
  const Backoff backoff{milliseconds(2'000), milliseconds(300'000), 2.0};
  EXPECT_EQ(backoff_delay(backoff, 1), milliseconds(2'000));
  EXPECT_EQ(backoff_delay(backoff, 2), milliseconds(4'000));
  EXPECT_EQ(backoff_delay(backoff, 8), milliseconds(256'000));
  EXPECT_EQ(backoff_delay(backoff, 9), milliseconds(300'000));
}

TEST(Backoff, EdgesStayInsideInitialAndCap) {
  const Backoff backoff{seconds(5), seconds(600), 2.0};
  EXPECT_EQ(backoff_delay(backoff, 0), seconds(5));
  EXPECT_EQ(backoff_delay(backoff, -3), seconds(5));
  EXPECT_EQ(backoff_delay(backoff, 1'000), seconds(600));
  EXPECT_EQ(backoff_delay(backoff, INT_MAX), seconds(600));
  // A cap below the first wait wins.
  EXPECT_EQ(backoff_delay({seconds(30), seconds(10), 2.0}, 1), seconds(10));
  // Factor 1.5: 1000, 1500, 2250, 3375 ms, then the 4 s cap.
  const Backoff slow{milliseconds(1'000), milliseconds(4'000), 1.5};
  EXPECT_EQ(backoff_delay(slow, 3), milliseconds(2'250));
  EXPECT_EQ(backoff_delay(slow, 4), milliseconds(3'375));
  EXPECT_EQ(backoff_delay(slow, 5), milliseconds(4'000));
  // A factor of 1 or less never grows the wait.
  EXPECT_EQ(backoff_delay({seconds(3), seconds(60), 1.0}, 50), seconds(3));
}

}  // namespace
}  // namespace countershade
