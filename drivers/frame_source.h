// The interface every frame source implements: a camera (V4L2), a recorded
// session (replay) or the virtual rig (sim). The daemon's capture thread pulls
// from it: a frame, then the projector triggers that arrived with it.
#pragma once

#include "pipeline/core/camera_frame.h"
#include "pipeline/core/status.h"
#include "pipeline/core/trigger_event.h"

namespace articula::drivers {

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // Fills *frame with the next frame, reusing its buffer. Blocks until one
  // arrives; returns an error when the source ends or fails.
  virtual Status Next(CameraFrame* frame) = 0;
  // Whether the source has a trigger device (or recorded triggers): then
  // pattern sync may take pattern indices from the triggers.
  virtual bool has_triggers() const { return false; }
  // Moves up to `max` trigger events that arrived since the last call into
  // `out`, in arrival order; returns how many. Called after each Next.
  virtual int TakeTriggers(TriggerEvent* /*out*/, int /*max*/) { return 0; }
  // From any thread: a blocked Next returns (an error) soon; sources whose
  // Next never blocks for long need not implement it.
  virtual void Interrupt() {}
  // After Next returned an error: whether that was the source's normal end
  // (a session or simulation played to its last frame) rather than a
  // failure (a device gone, a file that does not decode).
  virtual bool ended() const { return false; }
};

}  // namespace articula::drivers
