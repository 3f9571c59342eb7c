// The virtual rig behind the FrameSource interface: camera frames of a
// RigSimulator in sensor order, with the projector trigger of each, either
// as fast as they render (offline) or paced to the sensor clock (what the
// daemon will see from a live camera).
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>

#include <string>

#include "drivers/frame_source.h"
#include "pipeline/io/session.h"
#include "pipeline/sim/head_script.h"
#include "pipeline/sim/rig_simulator.h"

namespace articula::drivers {

// The daemon's virtual rig: the head sways and blinks, no speech.
struct VirtualRigOptions {
  std::string rig_id = "virtual-rig";
  std::string codec = "ps3+2";
  uint64_t seed = 1;
  double seconds = 0;  // 0: endless
  bool paced = true;
};

struct SimFrameSourceOptions {
  uint64_t frame_count = 0;  // frames to deliver; the source then ends
  bool paced = false;        // deliver no earlier than each frame's sensor time
};

class SimFrameSource final : public FrameSource {
 public:
  // A virtual rig of its own (errors name the option: "codec: ...").
  static Expected<std::unique_ptr<SimFrameSource>> Create(const VirtualRigOptions& options);
  // Frames of a simulator the caller keeps.
  SimFrameSource(sim::RigSimulator* simulator, const SimFrameSourceOptions& options,
                 const std::string& rig_id = "virtual-rig");
  Status Next(CameraFrame* frame) override;
  const io::RigDescription& rig() const override { return rig_; }
  int64_t frame_period_ns() const override { return simulator_->frame_period_ns(); }
  uint64_t sequence_origin() const override { return 0; }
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
  std::unique_ptr<sim::HeadScript> head_script_;  // Create's: what the simulator films
  std::unique_ptr<sim::RigSimulator> owned_;
  sim::RigSimulator* simulator_;
  SimFrameSourceOptions options_;
  io::RigDescription rig_;
  uint64_t next_ = 0;
  io::TriggerEvent trigger_;
  uint64_t next_trigger_ = 0;  // the next trigger TakeTriggers gives
  std::chrono::steady_clock::time_point start_;
};

}  // namespace articula::drivers
