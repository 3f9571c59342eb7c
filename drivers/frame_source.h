// The interface every frame source implements: a camera (V4L2), a recorded
// session (replay) or the virtual rig (sim). The daemon's capture thread pulls
// from it; implementations arrive with the virtual rig and daemon issues.
#pragma once

#include "pipeline/core/camera_frame.h"
#include "pipeline/core/status.h"

namespace articula::drivers {

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // Fills *frame with the next frame, reusing its buffer. Blocks until one
  // arrives; returns an error when the source ends or fails.
  virtual Status Next(CameraFrame* frame) = 0;
};

}  // namespace articula::drivers
