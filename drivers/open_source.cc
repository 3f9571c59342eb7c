#include "drivers/open_source.h"

#include "drivers/replay/session_source.h"
#include "drivers/sim/sim_frame_source.h"

namespace articula::drivers {

Expected<std::unique_ptr<FrameSource>> OpenSource(const SourceOptions& options) {
  if (options.kind == "sim") {
    VirtualRigOptions o;
    o.rig_id = options.rig_id;
    o.codec = options.codec;
    o.seed = options.sim_seed;
    o.seconds = options.sim_seconds;
    o.paced = !options.lossless;
    auto s = SimFrameSource::Create(o);
    if (!s) return s.status();
    return std::unique_ptr<FrameSource>(std::move(*s));
  }
  if (options.kind == "replay") {
    SessionSourceOptions o;
    o.rate = options.lossless ? 0 : options.replay_rate;
    o.loop = options.replay_loop;
    auto s = SessionSource::Open(options.replay_path, o);
    if (!s) return Status::Error("replay_path: " + s.message());
    return std::unique_ptr<FrameSource>(std::move(*s));
  }
  return Status::Error("source: \"" + options.kind + "\": expected sim or replay");
}

}  // namespace articula::drivers
