// SpscRing: everything pushed is popped once, in order, across two threads;
// a full ring refuses instead of blocking or growing.
#include "daemon/spsc_ring.h"

#include <cstdint>
#include <thread>

#include <gtest/gtest.h>

namespace articula::daemon {
namespace {

TEST(SpscRing, HoldsItsCapacityThenRefuses) {
  SpscRing<int> ring(5);
  ASSERT_EQ(ring.capacity(), 8u);  // rounded up to a power of two
  for (int i = 0; i < 8; ++i) ASSERT_TRUE(ring.TryPush(i));
  EXPECT_FALSE(ring.TryPush(99));
  EXPECT_EQ(ring.size(), 8u);
  int v = -1;
  ASSERT_TRUE(ring.TryPop(&v));
  EXPECT_EQ(v, 0);
  EXPECT_TRUE(ring.TryPush(8));  // one place freed
  for (int i = 1; i <= 8; ++i) {
    ASSERT_TRUE(ring.TryPop(&v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(ring.TryPop(&v));
  EXPECT_EQ(ring.size(), 0u);
}

// Two threads, a small ring (so both sides keep meeting full and empty), two
// million items: each arrives exactly once and in order.
TEST(SpscRing, TwoThreadsLoseNothingAndKeepOrder) {
  constexpr uint64_t kItems = 2'000'000;
  SpscRing<uint64_t> ring(16);
  std::thread producer([&] {
    for (uint64_t i = 0; i < kItems;)
      if (ring.TryPush(i)) ++i;
  });
  uint64_t expected = 0, out_of_order = 0;
  while (expected < kItems) {
    uint64_t v = 0;
    if (!ring.TryPop(&v)) continue;
    out_of_order += v != expected;
    expected = v + 1;
  }
  producer.join();
  EXPECT_EQ(out_of_order, 0u);
  EXPECT_EQ(expected, kItems);
  uint64_t extra = 0;
  EXPECT_FALSE(ring.TryPop(&extra));
}

}  // namespace
}  // namespace articula::daemon
