#include "daemon/ingest.h"

namespace articula::daemon {

Ingest::Ingest(drivers::FrameSource* source, FramePool* pool, SpscRing<int>* out)
    : source_(source), pool_(pool), out_(out) {}

Status Ingest::Run() {
  // A slot this thread holds but has not handed on (only the releasing
  // stage may free slots): reused for the next frame.
  int held = -1;
  while (!stop_.load(std::memory_order_relaxed)) {
    if (held < 0) held = pool_->TryAcquire();
    CameraFrame* target = held >= 0 ? &pool_->frame(held) : &scratch_;
    if (Status s = source_->Next(target); !s) return s;
    counters_.frames.fetch_add(1, std::memory_order_relaxed);
    if (held < 0) {
      counters_.dropped_no_slot.fetch_add(1, std::memory_order_relaxed);
      continue;
    }
    if (!out_->TryPush(held)) {
      counters_.dropped_queue_full.fetch_add(1, std::memory_order_relaxed);
      continue;  // the slot is kept and refilled by the next frame
    }
    held = -1;
    counters_.passed.fetch_add(1, std::memory_order_relaxed);
  }
  return Status::Ok();
}

}  // namespace articula::daemon
