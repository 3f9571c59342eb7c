#include "daemon/ingest.h"

#include <chrono>
#include <thread>

namespace articula::daemon {

Ingest::Ingest(drivers::FrameSource* source, FramePool* pool, SpscRing<int>* out, const IngestOptions& options)
    : source_(source), pool_(pool), out_(out), options_(options) {}

Status Ingest::Run() {
  int& held = held_;
  while (!stop_.load(std::memory_order_relaxed)) {
    if (held < 0) held = pool_->TryAcquire();
    while (options_.lossless && held < 0) {
      if (stop_.load(std::memory_order_relaxed)) return Status::Ok();
      std::this_thread::yield();
      held = pool_->TryAcquire();
    }
    CameraFrame* target = held >= 0 ? &pool_->frame(held) : &scratch_;
    if (Status s = source_->Next(target); !s) return s;
    if (options_.stamp_arrival)
      target->host_time_ns =
          std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
    counters_.frames.fetch_add(1, std::memory_order_relaxed);
    if (held < 0) {
      counters_.dropped_no_slot.fetch_add(1, std::memory_order_relaxed);
      continue;
    }
    bool passed = out_->TryPush(held);
    while (options_.lossless && !passed) {
      if (stop_.load(std::memory_order_relaxed)) return Status::Ok();
      std::this_thread::yield();
      passed = out_->TryPush(held);
    }
    if (!passed) {
      counters_.dropped_queue_full.fetch_add(1, std::memory_order_relaxed);
      continue;  // the slot is kept and refilled by the next frame
    }
    held = -1;
    counters_.passed.fetch_add(1, std::memory_order_relaxed);
  }
  return Status::Ok();
}

}  // namespace articula::daemon
