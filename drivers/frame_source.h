// The interface every frame source implements: a camera (V4L2), a recorded
// session (replay) or the virtual rig (sim). The daemon's capture thread pulls
// from it: a frame, then the projector triggers that arrived with it.
// Everything the daemon needs of a source is here, so it never asks which
// kind it has (drivers/open_source.h builds the configured one).
#pragma once

#include <cstdint>

#include "drivers/audio_source.h"
#include "pipeline/core/camera_frame.h"
#include "pipeline/core/status.h"
#include "pipeline/core/trigger_event.h"
#include "pipeline/io/session.h"

namespace articula::drivers {

// What a source lost before the daemon saw it.
struct SourceCounters {
  uint64_t triggers_dropped = 0;  // triggers it could not pass on (more than it buffers between two frames)
  uint64_t audio_dropped = 0;     // audio blocks nobody took in time
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // Fills *frame with the next frame, reusing its buffer. Blocks until one
  // arrives; returns an error when the source ends or fails.
  virtual Status Next(CameraFrame* frame) = 0;
  // The rig the frames come from: calibration, codec, rig id (a replayed
  // session's own; its pattern sync as recorded).
  virtual const io::RigDescription& rig() const = 0;
  // The camera's frame period: triggers and timestamps are checked on it.
  virtual int64_t frame_period_ns() const = 0;
  // The camera sequence of the stream's first frame, from which 3D frames
  // are numbered (sync::FrameNumbering): a replayed session's recorded
  // origin, so that replaying numbers its 3D frames as recorded.
  virtual uint64_t sequence_origin() const = 0;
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
  // Any thread.
  virtual SourceCounters counters() const { return {}; }
  // The sound recorded with the frames, if the source has any.
  virtual AudioSource* audio() { return nullptr; }
};

}  // namespace articula::drivers
