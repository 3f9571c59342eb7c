// A recorded session as a stream of depth fields: its camera frames and
// triggers grouped as the daemon grouped them (sync::GroupAssembler with
// the session's recorded pattern sync and sequence origin) and
// reconstructed with the session's own rig description (calibration and
// codec). The input of the offline tools that work per 3D frame
// (`articula reconstruct SESSION`, `articula register`) and of articulad's
// registration reference (one 3D frame of a session).
#pragma once

#include <atomic>
#include <functional>
#include <string>

#include "pipeline/core/depth_field.h"
#include "pipeline/core/status.h"
#include "pipeline/io/session.h"
#include "pipeline/sync/group_assembler.h"
#include "pipeline/triangulate/triangulator.h"

namespace articula::reconstruct {

// The rig's description, read in a pass that skips the chunks, so the
// decoder exists before the first frame wherever the metadata sits.
Expected<io::RigDescription> ReadRig(const std::string& path);

// The session's grouping: its recorded pattern sync with the codec's
// pattern count; the error names the session and the field.
Expected<sync::GroupSyncOptions> SessionGrouping(const std::string& path, const io::RigDescription& rig,
                                                 int pattern_count);

struct DepthFrame {
  sync::FrameIdentity id;             // index, first camera sequence and its time
  const DepthField* depth = nullptr;  // valid during the call only
};

struct SessionDepthStats {
  sync::GroupStats groups;
  sync::PatternAssignerCounters patterns;
  uint64_t reconstructed = 0;
  double compute_ms = 0;   // decode and triangulate
  io::SessionInfo info;
};

// Calls `on_frame` for each 3D frame whose index passes `want` (all when
// empty), in order. `on_frame` returns an error to stop with it, or sets
// `*stop` to end early without one.
using DepthCallback = std::function<Status(const DepthFrame&, bool* stop)>;
Expected<SessionDepthStats> ForEachDepthField(const std::string& path, const io::RigDescription& rig,
                                              const Triangulator::Options& triangulator,
                                              const std::function<bool(uint64_t)>& want, const DepthCallback& on_frame);

// One 3D frame of a session, reconstructed (the others are not decoded).
// Fails, naming the session and its range of 3D frames, when it has no
// frame `index`.
Expected<DepthField> ReadDepthFrame(const std::string& path, const io::RigDescription& rig,
                                    const Triangulator::Options& triangulator, uint64_t index);

}  // namespace articula::reconstruct
