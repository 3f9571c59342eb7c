#include "daemon/sync_stage.h"

#include <stdexcept>
#include <string>

namespace articula::daemon {

namespace {
const sync::GroupSyncOptions& Checked(const sync::GroupSyncOptions& o) {
  const int n = o.patterns.pattern_count;
  if (n < 1 || n > kMaxPatterns)
    throw std::invalid_argument("sync stage: pattern_count must be 1.." + std::to_string(kMaxPatterns) + ", got " +
                                std::to_string(n));
  return o;
}

sync::GroupSyncOptions FrameTags(int pattern_count) {
  sync::GroupSyncOptions o;
  o.patterns.mode = sync::PatternAssignerOptions::Mode::kFrameTag;
  o.patterns.pattern_count = pattern_count;
  return o;
}

}  // namespace

SyncStage::SyncStage(int pattern_count, FramePool* pool, SpscRing<int>* in, SpscRing<SlotGroup>* out,
                     SpscRing<SlotGroup>* done, bool lossless)
    : SyncStage(FrameTags(pattern_count), pool, in, out, done, lossless, nullptr) {}

SyncStage::SyncStage(const sync::GroupSyncOptions& options, FramePool* pool, SpscRing<int>* in,
                     SpscRing<SlotGroup>* out, SpscRing<SlotGroup>* done, bool lossless,
                     SpscRing<TriggerEvent>* triggers)
    : pattern_count_(Checked(options).patterns.pattern_count),
      pool_(pool),
      in_(in),
      out_(out),
      done_(done),
      lossless_(lossless),
      triggers_(triggers),
      sync_(options) {}

bool SyncStage::Place(int slot, int frames_behind) {
  using Step = sync::GroupSync::Placement::Step;
  const CameraFrame& frame = pool_->frame(slot);
  sync_.TakeTriggers(frame.sensor_time_ns, [this](TriggerEvent* t) { return triggers_ && triggers_->TryPop(t); });
  const sync::GroupSync::Placement p = frames_behind < 0 ? sync_.Decide(frame) : sync_.Offer(frame, frames_behind);
  if (p.step == Step::kWait) return false;
  if (p.discarded > 0) {
    Free(partial_.slots.data(), partial_.count);
    partial_.count = 0;
  }
  if (p.step == Step::kDropped) {
    pool_->Release(slot);
    return true;
  }
  partial_.slots[static_cast<size_t>(partial_.count++)] = slot;
  if (p.step != Step::kCompleted) return true;
  partial_.id = p.group;
  partial_.last_host_time_ns = frame.host_time_ns;
  if (out_->TryPush(partial_)) {
    counters_.groups.fetch_add(1, std::memory_order_relaxed);
  } else {
    Free(partial_.slots.data(), partial_.count);
    counters_.groups_dropped_behind.fetch_add(1, std::memory_order_relaxed);
  }
  partial_.count = 0;
  return true;
}

void SyncStage::Free(const int* slots, int count) {
  for (int i = 0; i < count; ++i) pool_->Release(slots[i]);
}

bool SyncStage::Step() {
  bool worked = false;
  SlotGroup finished;
  while (done_->TryPop(&finished)) {
    Free(finished.slots.data(), finished.count);
    worked = true;
  }
  // A bounded batch, so that returned groups are freed often.
  // Lossless: a frame is taken only while decode's ring has room for the
  // group it may complete (this stage alone fills that ring, so its size
  // only shrinks meanwhile).
  const auto room = [&] { return !lossless_ || out_->size() < out_->capacity(); };
  for (int budget = 4 * pattern_count_; budget > 0 && room(); --budget) {
    int slot = waiting_;
    if (slot < 0 && !in_->TryPop(&slot)) break;
    // The frames behind it first, then its triggers: every trigger that
    // came before those frames is in the ring (ingest pushes triggers first).
    const int behind = static_cast<int>(in_->size());
    if (!Place(slot, behind)) {
      if (waiting_ < 0) worked = true;  // took it from the ring
      waiting_ = slot;
      break;
    }
    waiting_ = -1;
    worked = true;
  }
  if (worked) Publish();
  return worked;
}

bool SyncStage::Flush() {
  if (waiting_ < 0) return false;
  // Lossless: the group this frame may complete needs room in decode's
  // ring; until then the dataflow keeps calling.
  if (lossless_ && out_->size() >= out_->capacity()) return false;
  const int slot = waiting_;
  waiting_ = -1;
  (void)Place(slot, -1);
  Publish();
  return true;
}

void SyncStage::Finish() {
  if (waiting_ >= 0) {
    pool_->Release(waiting_);
    waiting_ = -1;
  }
  sync_.Finish();
  Free(partial_.slots.data(), partial_.count);
  partial_.count = 0;
  SlotGroup finished;
  while (done_->TryPop(&finished)) Free(finished.slots.data(), finished.count);
  Publish();
}

void SyncStage::Publish() {
  const sync::GroupStats& s = sync_.group_stats();
  counters_.frames.store(s.frames_in, std::memory_order_relaxed);
  counters_.groups_broken.store(s.groups_dropped, std::memory_order_relaxed);
  counters_.frames_dropped.store(s.frames_dropped, std::memory_order_relaxed);
  counters_.sequence_gaps.store(s.sequence_gaps, std::memory_order_relaxed);
  const sync::PatternAssignerCounters& a = sync_.pattern_counters();
  counters_.frames_without_pattern.store(a.unknown, std::memory_order_relaxed);
  counters_.trigger_glitches.store(a.trigger_glitches, std::memory_order_relaxed);
  counters_.duplicate_triggers.store(a.duplicate_triggers, std::memory_order_relaxed);
  counters_.timestamp_jumps.store(a.timestamp_jumps, std::memory_order_relaxed);
}

}  // namespace articula::daemon
