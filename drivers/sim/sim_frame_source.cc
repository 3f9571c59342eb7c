#include "drivers/sim/sim_frame_source.h"

#include <thread>

namespace articula::drivers {

SimFrameSource::SimFrameSource(sim::RigSimulator* simulator, const SimFrameSourceOptions& options)
    : simulator_(simulator), options_(options), start_(std::chrono::steady_clock::now()) {}

Status SimFrameSource::Next(CameraFrame* frame) {
  if (next_ >= options_.frame_count)
    return Status::Error("virtual rig: end of the simulated session after " + std::to_string(next_) + " frames");
  simulator_->RenderFrame(next_, frame);
  if (options_.paced)
    std::this_thread::sleep_until(start_ + std::chrono::nanoseconds(frame->sensor_time_ns - simulator_->FrameTimeNs(0)));
  // The projector is triggered by the camera's exposure signal: one trigger
  // per frame, same counter and time.
  trigger_.sequence = frame->sequence;
  trigger_.time_ns = frame->sensor_time_ns;
  trigger_.pattern_index = frame->pattern_index;
  ++next_;
  return Status::Ok();
}

int SimFrameSource::TakeTriggers(TriggerEvent* out, int max) {
  // Every trigger fired by the end of the last delivered frame's exposure:
  // its own and the next frame's (a camera delivers a frame after its
  // exposure; the trigger device reports triggers as they fire).
  int n = 0;
  const uint64_t n_patterns = static_cast<uint64_t>(simulator_->pattern_count());
  while (n < max && next_trigger_ <= next_ && next_trigger_ < options_.frame_count) {
    out[n++] = {next_trigger_, simulator_->FrameTimeNs(next_trigger_), static_cast<int>(next_trigger_ % n_patterns)};
    ++next_trigger_;
  }
  return n;
}

}  // namespace articula::drivers
