#include "pipeline/sync/group_assembler.h"

#include <utility>

namespace articula::sync {

namespace {
GroupSyncOptions FrameTags(int pattern_count) {
  GroupSyncOptions o;
  o.patterns.mode = PatternAssignerOptions::Mode::kFrameTag;
  o.patterns.pattern_count = pattern_count;
  return o;
}
}  // namespace

GroupAssembler::GroupAssembler(int pattern_count) : sync_(FrameTags(pattern_count)) {}

void GroupAssembler::Push(const CameraFrame& frame, const GroupSink& on_group) {
  CameraFrame copy;
  if (!spare_.empty()) {
    copy.image = std::move(spare_.back());
    spare_.pop_back();
  }
  frame.image.copyTo(copy.image);
  copy.sequence = frame.sequence;
  copy.sensor_time_ns = frame.sensor_time_ns;
  copy.host_time_ns = frame.host_time_ns;
  copy.pattern_index = frame.pattern_index;
  frames_.push_back(std::move(copy));
  Drain(false, on_group);
}

void GroupAssembler::Finish(const GroupSink& on_group) {
  Drain(true, on_group);
  sync_.Finish();
  partial_.frames.clear();
}

void GroupAssembler::Drain(bool ended, const GroupSink& on_group) {
  using Step = GroupSync::Placement::Step;
  const auto pop = [this](TriggerEvent* t) {
    if (triggers_.empty()) return false;
    *t = triggers_.front();
    triggers_.pop_front();
    return true;
  };
  while (!frames_.empty()) {
    CameraFrame& frame = frames_.front();
    sync_.TakeTriggers(frame.sensor_time_ns, pop);
    const GroupSync::Placement p =
        ended ? sync_.Decide(frame) : sync_.Offer(frame, static_cast<int>(frames_.size()) - 1);
    if (p.step == Step::kWait) return;
    if (p.discarded > 0) {
      for (CameraFrame& f : partial_.frames) spare_.push_back(std::move(f.image));
      partial_.frames.clear();
    }
    if (p.step == Step::kDropped) {
      spare_.push_back(std::move(frame.image));
    } else {
      partial_.frames.push_back(std::move(frame));
    }
    frames_.pop_front();
    if (p.step != Step::kCompleted) continue;
    partial_.id = p.group;
    on_group(partial_);
    for (CameraFrame& f : partial_.frames)
      if (!f.image.empty()) spare_.push_back(std::move(f.image));
    partial_.frames.clear();
  }
}

}  // namespace articula::sync
