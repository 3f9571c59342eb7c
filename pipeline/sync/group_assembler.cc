#include "pipeline/sync/group_assembler.h"

namespace articula::sync {

bool GroupAssembler::Options::IsValid(std::string* error) const {
  if (pattern_count < 1 || pattern_count > 64) {
    if (error) *error = "sync: pattern_count must be 1..64, got " + std::to_string(pattern_count);
    return false;
  }
  return true;
}

void GroupAssembler::DropPartial() {
  if (partial_.frames.empty()) return;
  ++stats_.groups_dropped;
  stats_.frames_dropped += partial_.frames.size();
  partial_.frames.clear();
}

std::optional<PatternGroup> GroupAssembler::Push(const CameraFrame& frame) {
  ++stats_.frames_in;
  if (have_last_ && frame.sequence > last_sequence_ + 1) stats_.sequence_gaps += frame.sequence - last_sequence_ - 1;
  const bool continues = !partial_.frames.empty() && frame.sequence == last_sequence_ + 1 &&
                         frame.pattern_index == static_cast<int>(partial_.frames.size());
  have_last_ = true;
  last_sequence_ = frame.sequence;
  if (!continues) {
    DropPartial();
    if (frame.pattern_index != 0) {
      ++stats_.frames_dropped;
      return std::nullopt;
    }
    partial_.first_sequence = frame.sequence;
    partial_.sensor_time_ns = frame.sensor_time_ns;
  }
  CameraFrame copy = frame;
  copy.image = frame.image.clone();
  partial_.frames.push_back(std::move(copy));
  if (static_cast<int>(partial_.frames.size()) < options_.pattern_count) return std::nullopt;
  ++stats_.groups;
  PatternGroup done = std::move(partial_);
  partial_ = PatternGroup();
  return done;
}

void GroupAssembler::Finish() { DropPartial(); }

}  // namespace articula::sync
