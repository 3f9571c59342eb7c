#include "daemon/ingest.h"

#include "daemon/clock.h"

#include <chrono>
#include <thread>

namespace articula::daemon {

Ingest::Ingest(drivers::FrameSource* source, FramePool* pool, SpscRing<int>* out, const IngestOptions& options,
               SpscRing<TriggerEvent>* triggers, RecordTap* record)
    : source_(source), pool_(pool), out_(out), triggers_(triggers), record_(record), options_(options) {}

void Ingest::TakeTriggers() {
  TriggerEvent t[16];
  for (int n = source_->TakeTriggers(t, 16); n > 0; n = source_->TakeTriggers(t, 16)) {
    counters_.triggers.fetch_add(static_cast<uint64_t>(n), std::memory_order_relaxed);
    for (int i = 0; i < n; ++i) {
      if (record_) record_->OfferTrigger(t[i]);
      if (!triggers_) continue;
      bool passed = triggers_->TryPush(t[i]);
      while (options_.lossless && !passed && !stop_.load(std::memory_order_relaxed)) {
        std::this_thread::yield();
        passed = triggers_->TryPush(t[i]);
      }
      if (!passed) counters_.triggers_dropped.fetch_add(1, std::memory_order_relaxed);
    }
    if (n < 16) break;
  }
}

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
    if (Status s = source_->Next(target); !s) {
      // Stop() interrupts a source blocked in Next: that is no failure.
      return stop_.load(std::memory_order_relaxed) ? Status::Ok() : s;
    }
    if (options_.stamp_arrival)
      target->host_time_ns = NowNs();
    counters_.frames.fetch_add(1, std::memory_order_relaxed);
    // Triggers first: sync may need a frame's trigger to place it.
    TakeTriggers();
    if (record_) record_->OfferFrame(*target, options_.lossless, stop_);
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
