// The capture stage: the daemon's capture thread pulls every frame from the
// source into a frame-pool slot and hands the slot to pattern sync over a
// ring. It never waits for the pipeline: when no slot is free or the ring is
// full the frame is still read from the source (the camera is never
// stalled), dropped and counted by cause; sync then drops its whole group.
#pragma once

#include <atomic>
#include <cstdint>

#include "daemon/frame_pool.h"
#include "daemon/record_tap.h"
#include "daemon/spsc_ring.h"
#include "drivers/frame_source.h"

namespace articula::daemon {

// Counters other threads may read while the stage runs (status reports).
struct IngestCounters {
  std::atomic<uint64_t> frames{0};              // read from the source
  std::atomic<uint64_t> passed{0};              // handed to sync
  std::atomic<uint64_t> dropped_no_slot{0};     // the pool was empty
  std::atomic<uint64_t> dropped_queue_full{0};  // sync's ring was full
  std::atomic<uint64_t> triggers{0};            // trigger events from the source
  std::atomic<uint64_t> triggers_dropped{0};    // sync's trigger ring was full
};

struct IngestOptions {
  // Replay as fast as possible, for tests and benchmarks: instead of
  // dropping, wait for a slot and for room in the ring, which only a source
  // that can be paused (a recording) allows.
  bool lossless = false;
  // Set each frame's host_time_ns to its arrival here (host monotonic
  // clock, the one latency is measured on), as a camera driver stamps it.
  bool stamp_arrival = false;
};

class Ingest {
 public:
  // The stage takes slots from `pool` (it is the pool's acquiring thread)
  // and pushes them to `out` (it is the ring's producer), and the source's
  // trigger events to `triggers` (optional). With a `record` tap, every
  // frame and trigger read is offered to it first.
  Ingest(drivers::FrameSource* source, FramePool* pool, SpscRing<int>* out, const IngestOptions& options = {},
         SpscRing<TriggerEvent>* triggers = nullptr, RecordTap* record = nullptr);

  // The capture loop, on the calling thread: until the source ends or fails
  // (its status is returned) or Stop() is called (Ok).
  Status Run();
  // From any thread: Run returns after the frame it is reading.
  void Stop() { stop_.store(true, std::memory_order_relaxed); }

  const IngestCounters& counters() const { return counters_; }
  // After Run: the slot capture took for a next frame that never came (-1:
  // none); it is out of the pool until the pool is destroyed.
  int held_slot() const { return held_; }

 private:
  void TakeTriggers();
  drivers::FrameSource* source_;
  FramePool* pool_;
  SpscRing<int>* out_;
  SpscRing<TriggerEvent>* triggers_;
  RecordTap* record_;
  CameraFrame scratch_;  // where frames that find no slot are read, then dropped
  IngestOptions options_;
  // A slot this thread holds but has not handed on (only the releasing
  // stage may free slots): reused for the next frame.
  int held_ = -1;
  std::atomic<bool> stop_{false};
  IngestCounters counters_;
};

}  // namespace articula::daemon
