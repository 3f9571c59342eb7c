// Pattern sync as one decision, live and offline: camera frames and
// projector triggers in arrival order become complete pattern groups, each
// numbered once (FrameIdentity). PatternAssigner decides each frame's
// pattern, GroupTracker which frames form a group; this class adds what
// both paths must do alike: which triggers are fed before a frame is
// decided, how long a frame may wait for a late trigger, and the numbering.
// The daemon's sync stage drives it with frames in pool slots; the offline
// GroupAssembler with a recording's frames and triggers in file order (the
// order the daemon read them), so both group and count identically.
//
// Waiting is counted in frames, not time: a frame whose trigger may still
// come waits until max_wait_frames newer frames have arrived behind it.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "pipeline/core/camera_frame.h"
#include "pipeline/core/trigger_event.h"
#include "pipeline/sync/frame_identity.h"
#include "pipeline/sync/group_tracker.h"
#include "pipeline/sync/pattern_assigner.h"

namespace articula::sync {

struct GroupSyncOptions {
  PatternAssignerOptions patterns;  // pattern_count is the codec's
  int max_wait_frames = 2;          // newer frames a frame may wait behind for its trigger
  // Camera sequence of the stream's first frame (FrameNumbering); unset:
  // the first frame offered.
  std::optional<uint64_t> sequence_origin;
  bool IsValid(std::string* error) const;  // names the field and what was expected
};

class GroupSync {
 public:
  explicit GroupSync(const GroupSyncOptions& options);  // options valid (IsValid)

  // Before a frame is offered: the triggers that may concern it, taken in
  // arrival order from pop (bool pop(TriggerEvent*), false when none is
  // waiting) up to two frame periods past the frame's window. That is
  // enough to decide it (the first trigger beyond the window closes it, the
  // second outvotes a glitch in the first), and never so many at once that
  // the assigner's history forgets the ones this frame needs. The first
  // trigger beyond is held for a later frame.
  template <typename Pop>
  void TakeTriggers(int64_t frame_time_ns, Pop&& pop) {
    const int64_t horizon = TriggerHorizonNs(frame_time_ns);
    for (;;) {
      if (!have_held_) {
        if (!pop(&held_)) return;
        have_held_ = true;
      }
      if (held_.time_ns > horizon) return;
      assigner_.AddTrigger(held_);
      have_held_ = false;
    }
  }

  struct Placement {
    enum class Step {
      kWait,       // its trigger may still come: offer the same frame again later
      kDropped,    // in no group (not pattern 0, and not continuing one)
      kJoined,     // joined the group being formed (first: as its first frame)
      kCompleted,  // completed the group: deliver it as `group`
    };
    Step step = Step::kDropped;
    int discarded = 0;   // frames of the group being formed, discarded before this frame
    bool first = false;  // the frame begins a group (kJoined, or kCompleted with one pattern)
    FrameIdentity group;
  };
  // The next frame in sensor order; frames_behind: newer frames already
  // arrived behind it. Waits (kWait) only while frames_behind is below
  // max_wait_frames.
  Placement Offer(const CameraFrame& frame, int frames_behind);
  // Decides the frame now, with the triggers known (the stream ended).
  Placement Decide(const CameraFrame& frame) { return Place(frame, false); }
  // The stream ended: a partial group is discarded (counted); its frames.
  int Finish() { return tracker_.Finish(); }

  const GroupStats& group_stats() const { return tracker_.stats(); }
  const PatternAssignerCounters& pattern_counters() const { return assigner_.counters(); }
  const GroupSyncOptions& options() const { return options_; }
  int pattern_count() const { return options_.patterns.pattern_count; }

 private:
  int64_t TriggerHorizonNs(int64_t frame_time_ns) const;
  Placement Place(const CameraFrame& frame, bool may_wait);

  GroupSyncOptions options_;
  PatternAssigner assigner_;
  GroupTracker tracker_;
  FrameNumbering numbering_;
  bool have_origin_ = false;
  TriggerEvent held_;
  bool have_held_ = false;
  FrameIdentity forming_;  // the group being formed: its first frame
};

}  // namespace articula::sync
