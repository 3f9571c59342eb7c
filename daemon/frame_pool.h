// Preallocated camera frames, handed between the daemon's stages by slot
// index so that frames move without copying or allocating. The capture
// thread takes a free slot for each arriving frame (TryAcquire; none free
// means the pipeline is behind, and the caller drops and counts the frame)
// and the one stage that finishes with frames gives them back (Release).
// Both ends are lock-free: the free list is an SpscRing whose producer is the
// releasing thread and whose consumer is the capture thread.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "daemon/spsc_ring.h"
#include "pipeline/core/camera_frame.h"

namespace articula::daemon {

class FramePool {
 public:
  // `slots` frames of `size` (8-bit grey), all free.
  FramePool(int slots, cv::Size size);

  int capacity() const { return static_cast<int>(frames_.size()); }
  CameraFrame& frame(int slot) { return frames_[static_cast<size_t>(slot)]; }
  const CameraFrame& frame(int slot) const { return frames_[static_cast<size_t>(slot)]; }

  // Capture thread only: a free slot, or -1 when every slot is in use.
  int TryAcquire();
  // Releasing thread only: the slot is free again.
  void Release(int slot);
  // Slots free now (for status; approximate while the pipeline runs).
  int free_slots() const { return static_cast<int>(free_.size()); }

 private:
  std::vector<CameraFrame> frames_;
  SpscRing<int> free_;
};

}  // namespace articula::daemon
