// The virtual rig behind the FrameSource interface: camera frames of a
// RigSimulator in sensor order, with the projector trigger of each, either
// as fast as they render (offline) or paced to the sensor clock (what the
// daemon will see from a live camera).
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>

#include "drivers/frame_source.h"
#include "pipeline/io/session.h"
#include "pipeline/sim/rig_simulator.h"

namespace articula::drivers {

struct SimFrameSourceOptions {
  uint64_t frame_count = 0;  // frames to deliver; the source then ends
  bool paced = false;        // deliver no earlier than each frame's sensor time
};

class SimFrameSource final : public FrameSource {
 public:
  SimFrameSource(sim::RigSimulator* simulator, const SimFrameSourceOptions& options);
  Status Next(CameraFrame* frame) override;
  // One trigger per frame (the one that showed its pattern), each given
  // once it has fired by the end of a delivered frame's exposure: with
  // frame k come the triggers up to k + 1.
  bool has_triggers() const override { return true; }
  int TakeTriggers(TriggerEvent* out, int max) override;
  // The trigger that showed the last delivered frame's pattern.
  const io::TriggerEvent& last_trigger() const { return trigger_; }
  uint64_t delivered() const { return next_; }
  bool ended() const override { return next_ >= options_.frame_count; }

 private:
  sim::RigSimulator* simulator_;
  SimFrameSourceOptions options_;
  uint64_t next_ = 0;
  io::TriggerEvent trigger_;
  uint64_t next_trigger_ = 0;  // the next trigger TakeTriggers gives
  std::chrono::steady_clock::time_point start_;
};

}  // namespace articula::drivers
