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

sync::PatternAssignerOptions FrameTags(int pattern_count) {
  sync::PatternAssignerOptions o;
  o.mode = sync::PatternAssignerOptions::Mode::kFrameTag;
  o.pattern_count = pattern_count;
  return o;
}

}  // namespace

SyncStage::SyncStage(int pattern_count, FramePool* pool, SpscRing<int>* in, SpscRing<SlotGroup>* out,
                     SpscRing<SlotGroup>* done, bool lossless)
    : SyncStage(FrameTags(pattern_count), pool, in, out, done, lossless, nullptr) {}

SyncStage::SyncStage(const sync::PatternAssignerOptions& patterns, FramePool* pool, SpscRing<int>* in,
                     SpscRing<SlotGroup>* out, SpscRing<SlotGroup>* done, bool lossless,
                     SpscRing<TriggerEvent>* triggers, int max_wait_frames)
    : pattern_count_(CheckedPatternCount(patterns.pattern_count)),
      pool_(pool),
      in_(in),
      out_(out),
      done_(done),
      lossless_(lossless),
      triggers_(triggers),
      max_wait_frames_(max_wait_frames),
      assigner_(patterns),
      tracker_(patterns.pattern_count) {}

void SyncStage::DrainTriggers(int64_t frame_time_ns) {
  // Triggers up to two frame periods past the frame's window: enough to
  // decide it (the first trigger beyond the window closes it, the second
  // outvotes a glitch in the first), and never so many at once that the
  // assigner's history (64) forgets the ones this frame needs, as a backlog
  // after a stall would.
  const sync::PatternAssignerOptions& o = assigner_.options();
  const int64_t up_to = frame_time_ns - o.trigger_offset_ns + o.tolerance_ns + 2 * o.frame_period_ns;
  for (;;) {
    if (!have_trigger_) {
      if (!triggers_ || !triggers_->TryPop(&trigger_)) return;
      have_trigger_ = true;
    }
    if (trigger_.time_ns > up_to) return;  // kept for a later frame
    assigner_.AddTrigger(trigger_);
    have_trigger_ = false;
  }
}

void SyncStage::Place(int slot, int pattern) {
  const CameraFrame& frame = pool_->frame(slot);
  const sync::GroupTracker::Result r = tracker_.Push(frame.sequence, pattern);
  if (r.discarded > 0) {
    Free(partial_.slots.data(), partial_.count);
    partial_.count = 0;
  }
  if (r.step == sync::GroupTracker::Step::kDropped) {
    pool_->Release(slot);
    return;
  }
  if (partial_.count == 0) {
    partial_.first_sequence = frame.sequence;
    partial_.first_sensor_time_ns = frame.sensor_time_ns;
  }
  partial_.slots[static_cast<size_t>(partial_.count++)] = slot;
  if (r.step != sync::GroupTracker::Step::kCompleted) return;
  partial_.last_host_time_ns = frame.host_time_ns;
  if (out_->TryPush(partial_)) {
    counters_.groups.fetch_add(1, std::memory_order_relaxed);
  } else {
    Free(partial_.slots.data(), partial_.count);
    counters_.groups_dropped_behind.fetch_add(1, std::memory_order_relaxed);
  }
  partial_.count = 0;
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
  int slot = -1;
  // Lossless: a frame is taken only while decode's ring has room for the
  // group it may complete (this stage alone fills that ring, so its size
  // only shrinks meanwhile).
  const auto room = [&] { return !lossless_ || out_->size() < out_->capacity(); };
  for (int budget = 4 * pattern_count_; budget > 0 && room(); --budget) {
    if (waiting_ >= 0) {
      slot = waiting_;
    } else if (!in_->TryPop(&slot)) {
      break;
    }
    // Frames behind this one first, then the triggers: every trigger that
    // came before those frames is in (ingest pushes triggers first).
    const bool may_wait = in_->size() < static_cast<size_t>(max_wait_frames_);
    const CameraFrame& frame = pool_->frame(slot);
    DrainTriggers(frame.sensor_time_ns);
    int pattern = -1;
    if (assigner_.Assign(frame.sequence, frame.sensor_time_ns, frame.pattern_index, may_wait, &pattern) ==
        sync::PatternAssigner::Decision::kWait) {
      if (waiting_ < 0) worked = true;  // took it from the ring
      waiting_ = slot;
      break;
    }
    waiting_ = -1;
    worked = true;
    Place(slot, pattern);
  }
  if (worked) Publish();
  return worked;
}

bool SyncStage::Flush() {
  if (waiting_ < 0) return false;
  DrainTriggers(pool_->frame(waiting_).sensor_time_ns);
  // Lossless: the group this frame may complete needs room in decode's
  // ring; until then the dataflow keeps calling.
  if (lossless_ && out_->size() >= out_->capacity()) return false;
  const CameraFrame& frame = pool_->frame(waiting_);
  int pattern = -1;
  (void)assigner_.Assign(frame.sequence, frame.sensor_time_ns, frame.pattern_index, false, &pattern);
  const int slot = waiting_;
  waiting_ = -1;
  Place(slot, pattern);
  Publish();
  return true;
}

void SyncStage::Finish() {
  if (waiting_ >= 0) {
    pool_->Release(waiting_);
    waiting_ = -1;
  }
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
  const sync::PatternAssignerCounters& a = assigner_.counters();
  counters_.frames_without_pattern.store(a.unknown, std::memory_order_relaxed);
  counters_.trigger_glitches.store(a.trigger_glitches, std::memory_order_relaxed);
  counters_.duplicate_triggers.store(a.duplicate_triggers, std::memory_order_relaxed);
  counters_.timestamp_jumps.store(a.timestamp_jumps, std::memory_order_relaxed);
}

}  // namespace articula::daemon
