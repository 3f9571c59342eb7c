#include "pipeline/sync/group_sync.h"

namespace articula::sync {

bool GroupSyncOptions::IsValid(std::string* error) const {
  if (!patterns.IsValid(error)) return false;
  if (max_wait_frames < 0) {
    if (error) *error = "trigger_wait_frames must be >= 0, got " + std::to_string(max_wait_frames);
    return false;
  }
  return true;
}

GroupSync::GroupSync(const GroupSyncOptions& options)
    : options_(options), assigner_(options.patterns), tracker_(options.patterns.pattern_count) {
  numbering_.pattern_count = options.patterns.pattern_count;
  if (options.sequence_origin) {
    numbering_.sequence_origin = *options.sequence_origin;
    have_origin_ = true;
  }
}

int64_t GroupSync::TriggerHorizonNs(int64_t frame_time_ns) const {
  const PatternAssignerOptions& o = options_.patterns;
  return frame_time_ns - o.trigger_offset_ns + o.tolerance_ns + 2 * o.frame_period_ns;
}

GroupSync::Placement GroupSync::Offer(const CameraFrame& frame, int frames_behind) {
  return Place(frame, frames_behind < options_.max_wait_frames);
}

GroupSync::Placement GroupSync::Place(const CameraFrame& frame, bool may_wait) {
  if (!have_origin_) {
    numbering_.sequence_origin = frame.sequence;
    have_origin_ = true;
  }
  Placement p;
  int pattern = -1;
  if (assigner_.Assign(frame.sequence, frame.sensor_time_ns, frame.pattern_index, may_wait, &pattern) ==
      PatternAssigner::Decision::kWait) {
    p.step = Placement::Step::kWait;
    return p;
  }
  const GroupTracker::Result r = tracker_.Push(frame.sequence, pattern);
  p.discarded = r.discarded;
  using TStep = GroupTracker::Step;
  if (r.step == TStep::kDropped) return p;
  p.first = r.step == TStep::kStarted || (r.step == TStep::kCompleted && pattern_count() == 1);
  if (p.first) {
    forming_.first_sequence = frame.sequence;
    forming_.sensor_time_ns = frame.sensor_time_ns;
    forming_.index = numbering_.IndexOf(frame.sequence);
  }
  if (r.step != TStep::kCompleted) {
    p.step = Placement::Step::kJoined;
    return p;
  }
  p.step = Placement::Step::kCompleted;
  p.group = forming_;
  return p;
}

}  // namespace articula::sync
