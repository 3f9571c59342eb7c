// Where recording taps the ingest boundary: while a recording runs, the
// capture thread copies every frame it reads (and every trigger) into a
// slot of the tap's own pool and hands it to the recorder thread over a
// ring, before pattern sync sees it, and whether or not processing has room
// for it: a recording holds every camera frame even when processing drops
// groups. The copy (300 KB, some 30 us) is the only cost on the capture
// thread; the disk is the recorder thread's. Frames are lost to a recording
// only when the disk falls behind by more than the pool (counted, and
// reported by the recorder).
#pragma once

#include <atomic>
#include <cstdint>
#include <thread>

#include <opencv2/core.hpp>

#include "daemon/frame_pool.h"
#include "daemon/spsc_ring.h"
#include "pipeline/core/trigger_event.h"

namespace articula::daemon {

struct RecordItem {
  int slot = -1;         // a frame in the tap's pool; -1: a trigger
  TriggerEvent trigger;
};

class RecordTap {
 public:
  RecordTap(int slots, cv::Size frame_size)
      : pool_(slots, frame_size), ring_(static_cast<size_t>(4 * slots)) {}

  // Capture thread. The frame is copied when the tap is active; lossless:
  // waits for a slot (until `stop`) rather than drop.
  void OfferFrame(const CameraFrame& frame, bool wait, const std::atomic<bool>& stop) {
    in_offer_.store(true);
    if (active_.load()) {
      int slot = pool_.TryAcquire();
      // Lossless: wait for the disk, unless the recording ends meanwhile
      // (stopped, or failed: then nobody frees slots any more).
      while (slot < 0 && wait && active_.load(std::memory_order_relaxed) && !stop.load(std::memory_order_relaxed)) {
        std::this_thread::yield();
        slot = pool_.TryAcquire();
      }
      if (slot < 0) {
        dropped_.fetch_add(1, std::memory_order_relaxed);
      } else {
        CameraFrame& dst = pool_.frame(slot);
        frame.image.copyTo(dst.image);
        dst.sequence = frame.sequence;
        dst.sensor_time_ns = frame.sensor_time_ns;
        dst.host_time_ns = frame.host_time_ns;
        dst.pattern_index = frame.pattern_index;
        Push({slot, {}});
      }
    }
    in_offer_.store(false);
  }
  void OfferTrigger(const TriggerEvent& trigger) {
    in_offer_.store(true);
    if (active_.load()) {
      // Triggers leave room in the ring for every slot's frame, so a frame
      // always finds room; a flood of triggers without frames is dropped.
      if (ring_.size() + static_cast<size_t>(pool_.capacity()) < ring_.capacity()) {
        Push({-1, trigger});
      } else {
        dropped_.fetch_add(1, std::memory_order_relaxed);
      }
    }
    in_offer_.store(false);
  }

  // Control side: starts or stops taking frames. After SetActive(false)
  // returns, the capture thread adds nothing more: what it took is in the
  // ring (pushed() counts it).
  void SetActive(bool active) {
    active_.store(active);
    if (!active)
      while (in_offer_.load()) {
      }
  }
  // The recorder thread, on a write error: stops taking frames at once,
  // without waiting for the capture thread (which may be waiting for a slot
  // only that thread frees). A frame already being offered may still land
  // in the ring; Recorder::Start drains it before the next recording.
  void Deactivate() { active_.store(false); }

  // Recorder thread: the ring's consumer and the pool's releasing thread.
  bool TryPop(RecordItem* item) { return ring_.TryPop(item); }
  const CameraFrame& frame(int slot) const { return pool_.frame(slot); }
  void Release(int slot) { pool_.Release(slot); }

  uint64_t pushed() const { return pushed_.load(); }
  uint64_t dropped() const { return dropped_.load(); }
  int capacity() const { return pool_.capacity(); }

 private:
  void Push(const RecordItem& item) {
    ring_.TryPush(item);  // never full for a frame (see OfferTrigger)
    pushed_.fetch_add(1);
  }
  FramePool pool_;
  SpscRing<RecordItem> ring_;
  std::atomic<bool> active_{false}, in_offer_{false};
  std::atomic<uint64_t> pushed_{0}, dropped_{0};
};

}  // namespace articula::daemon
