// The configured frame source, built in one place: the daemon (and any
// tool) asks for a source by kind and options and gets a FrameSource.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "drivers/frame_source.h"
#include "pipeline/core/status.h"

namespace articula::drivers {

struct SourceOptions {
  std::string kind = "sim";  // "sim" (the virtual rig) or "replay" (a recorded session)
  // Replay as fast as the consumer takes frames (the sim unpaced, the
  // session at rate 0), for lossless runs.
  bool lossless = false;
  // sim: the head sways and blinks, no speech.
  std::string rig_id = "virtual-rig";
  std::string codec = "ps3+2";
  uint64_t sim_seed = 1;
  double sim_seconds = 0;  // 0: endless
  // replay
  std::string replay_path;
  double replay_rate = 1;  // 1: as recorded; 0: unpaced
  bool replay_loop = false;
};

// Errors name the option at fault as the daemon's config names it
// ("codec: ...", "replay_path: ...").
Expected<std::unique_ptr<FrameSource>> OpenSource(const SourceOptions& options);

}  // namespace articula::drivers
