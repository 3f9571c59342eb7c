// The camera frames of the daemon: a SlotPool of preallocated 8-bit frames.
// The capture thread acquires (Ingest), the sync stage releases (SyncStage).
#pragma once

#include <opencv2/core.hpp>

#include "daemon/slot_pool.h"
#include "pipeline/core/camera_frame.h"

namespace articula::daemon {

class FramePool : public SlotPool<CameraFrame> {
 public:
  // `slots` frames of `size` (8-bit grey), all free; their pages are
  // touched here, not by the first frames the camera delivers.
  FramePool(int slots, cv::Size size)
      : SlotPool<CameraFrame>(slots, [size](CameraFrame& f) {
          f.image.create(size);
          f.image.setTo(0);
        }) {}
  CameraFrame& frame(int slot) { return item(slot); }
  const CameraFrame& frame(int slot) const { return item(slot); }
};

}  // namespace articula::daemon
