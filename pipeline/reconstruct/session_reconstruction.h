// Whole-session reconstruction behind `articula reconstruct SESSION -o DIR`:
// every 3D frame (or every Nth) into files named by its index, and
// DIR/summary.json with the grouping's counts.
#pragma once

#include <string>
#include <vector>

#include "pipeline/core/status.h"
#include "pipeline/mesh/grid_mesh.h"
#include "pipeline/triangulate/triangulator.h"

namespace articula::reconstruct {

struct SessionJob {
  std::string session, output_dir;
  int every = 1;                                    // every Nth 3D frame
  std::vector<std::string> formats = {"pcd", "ply", "png"};  // empty: no files (timing)
  Triangulator::Options triangulator;
  mesh::GridMeshOptions mesh;
};

struct SessionSummary {
  uint64_t frames = 0, groups = 0, groups_dropped = 0, frames_dropped = 0, sequence_gaps = 0, reconstructed = 0;
  uint64_t frames_without_pattern = 0, trigger_glitches = 0, duplicate_triggers = 0, timestamp_jumps = 0;
  std::string pattern_sync;  // the recorded pattern source: frame, trigger or timestamp
  double valid_fraction = 0, compute_ms = 0, wall_ms = 0;
  std::string warning;
};

// Uses the session's own rig description (calibration, codec and options).
Expected<SessionSummary> ReconstructSession(const SessionJob& job);

}  // namespace articula::reconstruct
