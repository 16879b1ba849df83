// The work clock: in deterministic mode only charged work advances it, exactly, from any thread;
// the steady clock otherwise (charges are no-ops there).
#include <gtest/gtest.h>

#include <chrono>
#include <thread>
#include <vector>

#include "vantage/core/work_clock.hpp"

namespace vantage {
namespace {

using std::chrono::milliseconds;
using std::chrono::nanoseconds;

TEST(WorkClock, DeterministicClockMovesOnlyByTheWorkCharged) {
  const WorkClock clock(true);
  EXPECT_TRUE(clock.deterministic());
  const auto t0 = clock.now();
  std::this_thread::sleep_for(milliseconds(20));
  EXPECT_EQ(clock.now(), t0);  // time passing is not work
  clock.charge(0.001, 3);
  EXPECT_EQ(clock.now() - t0, milliseconds(3));
  clock.charge(2.5e-4);
  EXPECT_EQ(clock.now() - t0, nanoseconds(3'250'000));
  clock.charge(-1.0);  // nothing negative, nothing for no units
  clock.charge(1.0, 0);
  EXPECT_EQ(clock.now() - t0, nanoseconds(3'250'000));
}

TEST(WorkClock, ChargesFromManyThreadsSumExactly) {
  const WorkClock clock(true);
  const auto t0 = clock.now();
  {
    std::vector<std::jthread> threads;
    for (int t = 0; t < 4; ++t)
      threads.emplace_back([&] {
        for (int i = 0; i < 10000; ++i) clock.charge(1.5e-6);
      });
  }
  EXPECT_EQ(clock.now() - t0, nanoseconds(4 * 10000 * 1500));
}

TEST(WorkClock, ParallelItemsArePastTheDeadlineByTheirIndex) {
  const WorkClock clock(true);
  clock.charge(1.0);
  const auto start = clock.now();
  const auto deadline = start + WorkClock::seconds(0.01);
  // Items of 3 ms start at 0, 3, 6, 9 and 12 ms: the first four are within 10 ms.
  EXPECT_FALSE(clock.past(deadline, start, 0, 0.003));
  EXPECT_FALSE(clock.past(deadline, start, 3, 0.003));
  EXPECT_TRUE(clock.past(deadline, start, 4, 0.003));
  EXPECT_EQ(clock.fit(deadline, 100, 0.003), 4u);
  EXPECT_EQ(clock.fit(deadline, 2, 0.003), 2u);
  EXPECT_EQ(clock.fit(deadline, 100, 0.0), 100u);
  // An item exactly at the deadline is not past it, as now() > deadline is not.
  EXPECT_FALSE(clock.past(deadline, start, 5, 0.002));
  EXPECT_EQ(clock.fit(deadline, 100, 0.002), 6u);
  clock.charge(0.02);  // past the deadline: nothing fits but what is granted anyway
  EXPECT_EQ(clock.fit(deadline, 100, 0.003), 0u);
  EXPECT_EQ(clock.fit(deadline, 100, 0.003, 1), 1u);
  // No deadline.
  EXPECT_EQ(clock.fit(WorkClock::time_point::max(), 7, 0.003), 7u);
  EXPECT_FALSE(clock.past(WorkClock::time_point::max(), start, 1'000'000, 0.003));
}

TEST(WorkClock, WallClockIgnoresCharges) {
  const WorkClock& clock = WorkClock::wall();
  EXPECT_FALSE(clock.deterministic());
  const auto before = clock.now();
  clock.charge(3600.0);  // an hour of nominal work moves nothing
  const auto after = clock.now();
  EXPECT_GE(after, before);
  EXPECT_LT(after - before, std::chrono::minutes(30));
  EXPECT_EQ(clock.fit(after, 9, 1.0), 9u);  // the items check the time themselves
}

TEST(WorkClock, SecondsSaturate) {
  EXPECT_EQ(WorkClock::seconds(0.25), milliseconds(250));
  EXPECT_EQ(WorkClock::seconds(-3.0), nanoseconds(0));
  // A budget of 1e300 s is no deadline, without overflow.
  const WorkClock clock(true);
  EXPECT_GT(clock.now() + WorkClock::seconds(1e300), clock.now() + WorkClock::seconds(1e9));
}

}  // namespace
}  // namespace vantage
