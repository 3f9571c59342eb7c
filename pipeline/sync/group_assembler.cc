#include "pipeline/sync/group_assembler.h"

namespace articula::sync {

bool GroupAssembler::Options::IsValid(std::string* error) const {
  if (pattern_count < 1 || pattern_count > 64) {
    if (error) *error = "sync: pattern_count must be 1..64, got " + std::to_string(pattern_count);
    return false;
  }
  return true;
}

std::optional<PatternGroup> GroupAssembler::Push(const CameraFrame& frame) {
  const GroupTracker::Result r = tracker_.Push(frame.sequence, frame.pattern_index);
  if (r.discarded > 0) partial_.frames.clear();
  if (r.step == GroupTracker::Step::kDropped) return std::nullopt;
  if (partial_.frames.empty()) {  // this frame starts a group
    partial_.first_sequence = frame.sequence;
    partial_.sensor_time_ns = frame.sensor_time_ns;
  }
  CameraFrame copy = frame;
  copy.image = frame.image.clone();
  partial_.frames.push_back(std::move(copy));
  if (r.step != GroupTracker::Step::kCompleted) return std::nullopt;
  PatternGroup done = std::move(partial_);
  partial_ = PatternGroup();
  return done;
}

void GroupAssembler::Finish() {
  tracker_.Finish();
  partial_.frames.clear();
}

}  // namespace articula::sync
