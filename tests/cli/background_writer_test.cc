// BackgroundWriter: writes run in submission order on another thread, the
// queue is bounded, and the first failure stops the rest and is reported.
#include "clients/cli/background_writer.h"

#include <atomic>
#include <chrono>
#include <vector>

#include <gtest/gtest.h>

namespace articula::cli {
namespace {

TEST(BackgroundWriter, RunsWritesInOrder) {
  std::vector<int> done;  // touched by the writer thread only until Finish
  BackgroundWriter writer(4);
  for (int i = 0; i < 1000; ++i)
    ASSERT_TRUE(writer.Submit([&done, i] {
      done.push_back(i);
      return Status::Ok();
    }));
  ASSERT_TRUE(writer.Finish());
  ASSERT_EQ(done.size(), 1000u);
  for (int i = 0; i < 1000; ++i) EXPECT_EQ(done[i], i);
}

TEST(BackgroundWriter, NeverHoldsMoreThanItsCapacity) {
  std::atomic<int> queued{0}, most{0};
  BackgroundWriter writer(3);
  for (int i = 0; i < 50; ++i) {
    const int now = ++queued;
    most = std::max(most.load(), now);
    ASSERT_TRUE(writer.Submit([&queued] {
      std::this_thread::sleep_for(std::chrono::microseconds(200));  // a slow disk
      --queued;
      return Status::Ok();
    }));
  }
  ASSERT_TRUE(writer.Finish());
  // Queued (3) plus the one being written, plus the one being submitted.
  EXPECT_LE(most.load(), 5);
}

TEST(BackgroundWriter, TheFirstFailureStopsTheRestAndIsReported) {
  std::atomic<int> ran{0};
  BackgroundWriter writer(2);
  Status first = Status::Ok();
  for (int i = 0; i < 100 && first.ok(); ++i)
    first = writer.Submit([&ran, i] {
      ++ran;
      return i == 10 ? Status::Error("disk full at write 10") : Status::Ok();
    });
  const Status finish = writer.Finish();
  EXPECT_FALSE(finish.ok());
  EXPECT_EQ(finish.message(), "disk full at write 10");
  if (!first.ok()) {
    EXPECT_EQ(first.message(), "disk full at write 10");
  }
  EXPECT_EQ(ran.load(), 11);  // writes 0..10, none after the failure
}

}  // namespace
}  // namespace articula::cli
