#include "drivers/sim/sim_frame_source.h"

#include <optional>
#include <thread>

namespace articula::drivers {

Expected<std::unique_ptr<SimFrameSource>> SimFrameSource::Create(const VirtualRigOptions& options) {
  auto head_script = std::make_unique<sim::HeadScript>(std::nullopt, sim::HeadMotionOptions(), options.seed);
  sim::RigSimulatorOptions rig_options;
  rig_options.codec.name = options.codec;
  rig_options.seed = options.seed;
  auto rig = sim::RigSimulator::Create(rig_options, head_script.get());
  if (!rig) return Status::Error("codec: " + rig.message());
  const uint64_t frames =
      options.seconds > 0 ? static_cast<uint64_t>(options.seconds * rig_options.frame_rate_hz) : UINT64_MAX;
  std::unique_ptr<SimFrameSource> s(new SimFrameSource(rig->get(), {frames, options.paced}, options.rig_id));
  s->head_script_ = std::move(head_script);
  s->owned_ = std::move(*rig);
  return s;
}

SimFrameSource::SimFrameSource(sim::RigSimulator* simulator, const SimFrameSourceOptions& options,
                               const std::string& rig_id)
    : simulator_(simulator), options_(options), rig_(simulator->Description(rig_id)),
      start_(std::chrono::steady_clock::now()) {}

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
