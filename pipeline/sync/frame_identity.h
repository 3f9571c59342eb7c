// The identity of a 3D frame, made once when its pattern group completes and
// carried with it everywhere (depth item, published headers, sessions,
// offline tools). Its index is a property of the stream, so a 3D frame has
// one index live, in a recording of that stream, and offline:
//   index = floor((first camera sequence - sequence_origin) / pattern_count)
// where sequence_origin is the camera sequence of the stream's first frame
// (a recording carries the origin of the stream it was taken from: a
// recording started mid-stream does not restart at 0). Groups never overlap
// in sequence, so indices are unique and increasing (docs/FORMATS.md,
// "3D frame identity").
#pragma once

#include <cstdint>

namespace articula::sync {

struct FrameIdentity {
  uint64_t index = 0;           // 3D frame index in its stream
  uint64_t first_sequence = 0;  // camera sequence of the group's first frame
  int64_t sensor_time_ns = 0;   // that frame's exposure start, camera clock
};

struct FrameNumbering {
  uint64_t sequence_origin = 0;
  int pattern_count = 5;
  // Sequences before the origin (never produced by a source) map to 0.
  uint64_t IndexOf(uint64_t first_sequence) const {
    return first_sequence < sequence_origin ? 0
                                            : (first_sequence - sequence_origin) / static_cast<uint64_t>(pattern_count);
  }
};

}  // namespace articula::sync
