// The pattern-sync stage: frames arrive from ingest as pool slots, in sensor
// order, and the source's trigger events on their own ring (ingest pushes a
// frame's triggers before the frame). sync::GroupSync (pipeline/sync)
// decides each frame's pattern and group exactly as offline tools do on a
// recording, and numbers each complete group; complete groups go on to
// decode as the slots of their frames. A frame whose trigger may still be
// on its way waits (the stage holds it) until max_wait_frames newer frames
// are queued behind it.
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
#include "pipeline/sync/frame_identity.h"
#include "pipeline/sync/group_sync.h"

namespace articula::daemon {

constexpr int kMaxPatterns = 16;

// A complete pattern group: its frames' pool slots in pattern order.
struct SlotGroup {
  std::array<int, kMaxPatterns> slots{};
  int count = 0;
  sync::FrameIdentity id;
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
  // Consumer of `in` (from ingest), of `triggers` (optional) and of `done`
  // (groups decode finished with), producer of `out` (to decode).
  // options.patterns.pattern_count in 1..kMaxPatterns; options valid.
  // Lossless: rather than drop a complete group decode has no room for, it
  // leaves frames waiting in `in` until there is room.
  SyncStage(const sync::GroupSyncOptions& options, FramePool* pool, SpscRing<int>* in, SpscRing<SlotGroup>* out,
            SpscRing<SlotGroup>* done, bool lossless = false, SpscRing<TriggerEvent>* triggers = nullptr);
  // Frame tags, numbered from the first frame (tests).
  SyncStage(int pattern_count, FramePool* pool, SpscRing<int>* in, SpscRing<SlotGroup>* out, SpscRing<SlotGroup>* done,
            bool lossless = false);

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
  // The frame in `slot`, offered (frames_behind >= 0) or decided now (-1);
  // false when it waits.
  bool Place(int slot, int frames_behind);
  void Publish();  // the sync's counts into the atomics

  int pattern_count_;
  FramePool* pool_;
  SpscRing<int>* in_;
  SpscRing<SlotGroup>* out_;
  SpscRing<SlotGroup>* done_;
  bool lossless_;
  SpscRing<TriggerEvent>* triggers_;
  sync::GroupSync sync_;
  int waiting_ = -1;  // the slot of a frame waiting for its trigger
  SlotGroup partial_;
  SyncCounters counters_;
};

}  // namespace articula::daemon
