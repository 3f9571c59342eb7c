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
  trigger_taken_ = false;
  ++next_;
  return Status::Ok();
}

int SimFrameSource::TakeTriggers(TriggerEvent* out, int max) {
  if (trigger_taken_ || max < 1) return 0;
  out[0] = trigger_;
  trigger_taken_ = true;
  return 1;
}

}  // namespace articula::drivers
