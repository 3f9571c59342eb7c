// Writes run in order on a thread of their own, so that rendering the next
// camera frames overlaps compressing and writing the last ones (the session
// writer is serial). Bounded: Submit waits while `capacity` writes are
// queued, so memory stays bounded when the disk is slower than the rig.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>

#include "pipeline/core/status.h"

namespace articula::cli {

class BackgroundWriter {
 public:
  explicit BackgroundWriter(size_t capacity);
  ~BackgroundWriter();  // waits for the queued writes
  BackgroundWriter(const BackgroundWriter&) = delete;
  BackgroundWriter& operator=(const BackgroundWriter&) = delete;

  // Queues a write. Returns the error of an earlier write if one failed
  // (the writes after a failure are not run).
  Status Submit(std::function<Status()> write);
  // Waits until every queued write has run; the first error, if any.
  Status Finish();

 private:
  void Run();

  std::mutex mu_;
  std::condition_variable changed_;
  std::deque<std::function<Status()>> queue_;
  const size_t capacity_;
  bool busy_ = false, stop_ = false;
  Status error_ = Status::Ok();
  std::thread thread_;
};

}  // namespace articula::cli
