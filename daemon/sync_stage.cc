#include "daemon/sync_stage.h"

#include <stdexcept>
#include <string>

namespace articula::daemon {

namespace {
int CheckedPatternCount(int n) {
  if (n < 1 || n > kMaxPatterns)
    throw std::invalid_argument("sync stage: pattern_count must be 1.." + std::to_string(kMaxPatterns) + ", got " +
                                std::to_string(n));
  return n;
}
}  // namespace

SyncStage::SyncStage(int pattern_count, FramePool* pool, SpscRing<int>* in, SpscRing<SlotGroup>* out,
                     SpscRing<SlotGroup>* done, bool lossless, SpscRing<TriggerEvent>* triggers)
    : pattern_count_(CheckedPatternCount(pattern_count)),
      pool_(pool),
      in_(in),
      out_(out),
      done_(done),
      lossless_(lossless),
      triggers_(triggers),
      tracker_(pattern_count) {}

void SyncStage::Free(const int* slots, int count) {
  for (int i = 0; i < count; ++i) pool_->Release(slots[i]);
}

bool SyncStage::Step() {
  bool worked = false;
  TriggerEvent trigger;
  while (triggers_ && triggers_->TryPop(&trigger)) worked = true;
  SlotGroup finished;
  while (done_->TryPop(&finished)) {
    Free(finished.slots.data(), finished.count);
    worked = true;
  }
  // A bounded batch, so that returned groups are freed often.
  int slot = -1;
  // Lossless: a frame is taken only while decode's ring has room for the
  // group it may complete (this stage alone fills that ring, so its size
  // only shrinks meanwhile).
  const auto room = [&] { return !lossless_ || out_->size() < out_->capacity(); };
  for (int budget = 4 * pattern_count_; budget > 0 && room() && in_->TryPop(&slot); --budget) {
    worked = true;
    const CameraFrame& frame = pool_->frame(slot);
    const sync::GroupTracker::Result r = tracker_.Push(frame.sequence, frame.pattern_index);
    if (r.discarded > 0) {
      Free(partial_.slots.data(), partial_.count);
      partial_.count = 0;
    }
    if (r.step == sync::GroupTracker::Step::kDropped) {
      pool_->Release(slot);
      continue;
    }
    if (partial_.count == 0) partial_.first_sequence = frame.sequence;
    partial_.slots[static_cast<size_t>(partial_.count++)] = slot;
    if (r.step != sync::GroupTracker::Step::kCompleted) continue;
    partial_.last_host_time_ns = frame.host_time_ns;
    if (out_->TryPush(partial_)) {
      counters_.groups.fetch_add(1, std::memory_order_relaxed);
    } else {
      Free(partial_.slots.data(), partial_.count);
      counters_.groups_dropped_behind.fetch_add(1, std::memory_order_relaxed);
    }
    partial_.count = 0;
  }
  if (worked) Publish();
  return worked;
}

void SyncStage::Finish() {
  tracker_.Finish();
  Free(partial_.slots.data(), partial_.count);
  partial_.count = 0;
  SlotGroup finished;
  while (done_->TryPop(&finished)) Free(finished.slots.data(), finished.count);
  Publish();
}

void SyncStage::Publish() {
  const sync::GroupStats& s = tracker_.stats();
  counters_.frames.store(s.frames_in, std::memory_order_relaxed);
  counters_.groups_broken.store(s.groups_dropped, std::memory_order_relaxed);
  counters_.frames_dropped.store(s.frames_dropped, std::memory_order_relaxed);
  counters_.sequence_gaps.store(s.sequence_gaps, std::memory_order_relaxed);
}

}  // namespace articula::daemon
