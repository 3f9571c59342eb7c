#include "daemon/ingest.h"

#include <thread>

namespace articula::daemon {

Ingest::Ingest(drivers::FrameSource* source, FramePool* pool, SpscRing<int>* out, bool lossless)
    : source_(source), pool_(pool), out_(out), lossless_(lossless) {}

Status Ingest::Run() {
  int& held = held_;
  while (!stop_.load(std::memory_order_relaxed)) {
    if (held < 0) held = pool_->TryAcquire();
    while (lossless_ && held < 0) {
      if (stop_.load(std::memory_order_relaxed)) return Status::Ok();
      std::this_thread::yield();
      held = pool_->TryAcquire();
    }
    CameraFrame* target = held >= 0 ? &pool_->frame(held) : &scratch_;
    if (Status s = source_->Next(target); !s) return s;
    counters_.frames.fetch_add(1, std::memory_order_relaxed);
    if (held < 0) {
      counters_.dropped_no_slot.fetch_add(1, std::memory_order_relaxed);
      continue;
    }
    bool passed = out_->TryPush(held);
    while (lossless_ && !passed) {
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
