// Pattern groups offline: a recording's camera frames and projector
// triggers, in the order the daemon read them (file order), through the
// same GroupSync as the daemon's sync stage, so a recording groups, drops
// and numbers exactly as it did live. Frames are copied while they wait to
// complete a group; a complete group is handed to the caller.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <vector>

#include "pipeline/core/camera_frame.h"
#include "pipeline/sync/group_sync.h"

namespace articula::sync {

struct PatternGroup {
  std::vector<CameraFrame> frames;  // pattern order
  FrameIdentity id;
};

class GroupAssembler {
 public:
  // options valid (GroupSyncOptions::IsValid).
  explicit GroupAssembler(const GroupSyncOptions& options) : sync_(options) {}
  // Tagged frames, numbered from the first frame (tests, simple streams).
  explicit GroupAssembler(int pattern_count);

  // Called for each complete group, in order. The group is the assembler's
  // and valid during the call: its frames' buffers are reused afterwards
  // (clone or move out an image to keep it).
  using GroupSink = std::function<void(PatternGroup& group)>;
  // A trigger, in arrival order.
  void AddTrigger(const TriggerEvent& trigger) { triggers_.push_back(trigger); }
  // A frame (its image is copied), in arrival order, after the triggers
  // that arrived before it.
  void Push(const CameraFrame& frame, const GroupSink& on_group);
  // The stream ended: frames still waiting are decided, a partial group is
  // counted as dropped.
  void Finish(const GroupSink& on_group);

  const GroupStats& stats() const { return sync_.group_stats(); }
  const PatternAssignerCounters& pattern_counters() const { return sync_.pattern_counters(); }

 private:
  void Drain(bool ended, const GroupSink& on_group);

  GroupSync sync_;
  std::deque<TriggerEvent> triggers_;  // arrived, not yet taken by sync
  std::deque<CameraFrame> frames_;     // arrived, not yet decided (the first may wait for its trigger)
  std::vector<cv::Mat1b> spare_;       // images of decided frames, reused for the next copies
  PatternGroup partial_;
};

}  // namespace articula::sync
