// The pattern-sync stage: frames arrive from ingest as pool slots, in sensor
// order, and the source's trigger events on their own ring;
// PatternAssigner (pipeline/sync) decides each frame's pattern index (from
// the triggers, the timestamps or the frame's tag), GroupTracker which
// frames form complete pattern groups; complete groups go on to decode as
// the slots of their frames. A frame whose trigger may still be on its way
// waits (the stage holds it) until max_wait_frames newer frames are queued
// behind it; triggers come before the frame that follows them, so a trigger
// one frame late is always seen.
// Nothing else is ever passed on: a broken group is discarded whole, its
// slots freed, and counted. This stage is the frame pool's one releasing
// thread: it frees the slots of what it drops and of the groups decode
// hands back when done with them.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>

#include "daemon/frame_pool.h"
#include "daemon/spsc_ring.h"
#include "pipeline/core/trigger_event.h"
#include "pipeline/sync/group_tracker.h"
#include "pipeline/sync/pattern_assigner.h"

namespace articula::daemon {

constexpr int kMaxPatterns = 16;

// A complete pattern group: its frames' pool slots in pattern order.
struct SlotGroup {
  std::array<int, kMaxPatterns> slots{};
  int count = 0;
  uint64_t first_sequence = 0;
  int64_t first_sensor_time_ns = 0;  // its first frame's exposure, camera clock
  int64_t last_host_time_ns = 0;  // when its last frame arrived (latency is measured from here)
};

// Counters other threads may read while the stage runs.
struct SyncCounters {
  std::atomic<uint64_t> frames{0};
  std::atomic<uint64_t> groups{0};               // passed to decode
  std::atomic<uint64_t> groups_broken{0};        // partial groups discarded
  std::atomic<uint64_t> frames_dropped{0};       // frames in no complete group
  std::atomic<uint64_t> sequence_gaps{0};        // frames missing by sequence number
  std::atomic<uint64_t> groups_dropped_behind{0};  // complete, but decode's ring was full
  // From the pattern assigner.
  std::atomic<uint64_t> frames_without_pattern{0};  // no single trustworthy pattern index
  std::atomic<uint64_t> trigger_glitches{0};
  std::atomic<uint64_t> duplicate_triggers{0};
  std::atomic<uint64_t> timestamp_jumps{0};
};

class SyncStage {
 public:
  // Consumer of `in` (from ingest) and of `done` (groups decode finished
  // with), producer of `out` (to decode). pattern_count in 1..kMaxPatterns.
  // Lossless: rather than drop a complete group decode has no room for, it
  // leaves frames waiting in `in` until there is room.
  SyncStage(int pattern_count, FramePool* pool, SpscRing<int>* in, SpscRing<SlotGroup>* out, SpscRing<SlotGroup>* done,
            bool lossless = false);
  // The general form: where pattern indices come from (patterns.pattern_count
  // in 1..kMaxPatterns; options valid) and the trigger ring (kTrigger).
  SyncStage(const sync::PatternAssignerOptions& patterns, FramePool* pool, SpscRing<int>* in,
            SpscRing<SlotGroup>* out, SpscRing<SlotGroup>* done, bool lossless, SpscRing<TriggerEvent>* triggers,
            int max_wait_frames = 2);

  // One pass over what is waiting; false when there was nothing to do (the
  // stage's thread then idles briefly).
  bool Step();
  // Capture ended and nothing more will come: a frame waiting for its
  // trigger is decided now. True when there was one (its group may now go
  // to decode).
  bool Flush();
  // A frame is held, waiting for its trigger or for room (Flush).
  bool waiting() const { return waiting_ >= 0; }
  // The stream ended: frames of a partial group are freed, and so are the
  // groups decode has handed back.
  void Finish();

  const SyncCounters& counters() const { return counters_; }

 private:
  void Free(const int* slots, int count);
  void Place(int slot, int pattern);  // the decided frame into its group
  void DrainTriggers(int64_t frame_time_ns);  // the triggers that may concern this frame
  void Publish();  // the tracker's counts into the atomics

  int pattern_count_;
  FramePool* pool_;
  SpscRing<int>* in_;
  SpscRing<SlotGroup>* out_;
  SpscRing<SlotGroup>* done_;
  bool lossless_;
  SpscRing<TriggerEvent>* triggers_;
  int max_wait_frames_;
  sync::PatternAssigner assigner_;
  sync::GroupTracker tracker_;
  int waiting_ = -1;  // the slot of a frame waiting for its trigger
  TriggerEvent trigger_;      // taken from the ring, not yet due (have_trigger_)
  bool have_trigger_ = false;
  SlotGroup partial_;
  SyncCounters counters_;
};

}  // namespace articula::daemon
