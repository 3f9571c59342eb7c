// Pattern synchronisation: turns the camera's frame stream into complete
// pattern groups (one 3D frame each). A group is `pattern_count` frames with
// pattern indices 0..N-1 and consecutive sensor sequence numbers; anything
// else (a dropped frame, a desynchronised projector) breaks the group, which
// is dropped whole and counted, never half-decoded. Identity comes from the
// frames themselves (sequence, pattern index), not from arrival order.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "pipeline/core/camera_frame.h"
#include "pipeline/sync/group_tracker.h"

namespace articula::sync {

struct PatternGroup {
  std::vector<CameraFrame> frames;  // pattern order
  uint64_t first_sequence = 0;
  int64_t sensor_time_ns = 0;       // of the first frame
};

class GroupAssembler {
 public:
  struct Options {
    int pattern_count = 5;
    bool IsValid(std::string* error) const;
  };
  explicit GroupAssembler(const Options& options) : options_(options), tracker_(options.pattern_count) {}

  // Takes a frame (its image is copied); returns a group when this frame completes one.
  std::optional<PatternGroup> Push(const CameraFrame& frame);
  // Ends the stream: a partial group left over is counted as dropped.
  void Finish();
  const GroupStats& stats() const { return tracker_.stats(); }

 private:
  Options options_;
  GroupTracker tracker_;  // the decisions; this class keeps the frames
  PatternGroup partial_;
};

}  // namespace articula::sync
