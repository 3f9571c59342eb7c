// Whole-session reconstruction behind `articula reconstruct SESSION -o DIR`.
#pragma once

#include <string>
#include <vector>

#include "pipeline/core/status.h"
#include "pipeline/mesh/grid_mesh.h"
#include "pipeline/triangulate/triangulator.h"

namespace articula::cli {

struct SessionJob {
  std::string session, output_dir;
  int every = 1;                                    // every Nth 3D frame
  std::vector<std::string> formats = {"pcd", "ply", "png"};  // empty: no files (timing)
  Triangulator::Options triangulator;
  mesh::GridMeshOptions mesh;
};

struct SessionSummary {
  uint64_t frames = 0, groups = 0, groups_dropped = 0, frames_dropped = 0, sequence_gaps = 0, reconstructed = 0;
  double valid_fraction = 0, compute_ms = 0, wall_ms = 0;
  std::string warning;
};

// Uses the session's own rig description (calibration, codec and options).
Expected<SessionSummary> ReconstructSession(const SessionJob& job);

}  // namespace articula::cli
