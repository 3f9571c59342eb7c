// The virtual rig's session recording behind `articula simulate` and
// `articula demo`: sentences spoken by Festival, filmed at 200 Hz, written to
// one MCAP session (and the ground truth beside it), all or nothing.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pipeline/core/status.h"
#include "pipeline/speech/phone_timeline.h"

namespace articula::cli {

struct SimulateJob {
  std::vector<std::string> sentences;
  double seconds = 0;        // <= 0: all the sentences
  uint64_t seed = 1;
  double noise = 1;          // camera noise relative to the default sensor
  std::string codec = "ps3+2";
  bool static_groups = false;
  std::string ground_truth_dir;  // empty: none
  int truth_every = 1;           // ground truth of every Nth 3D frame (7.7 MB each)
  std::string output;            // SESSION.mcap
};

struct SimulateSummary {
  double seconds = 0;
  uint64_t frames = 0, groups = 0;
  size_t sentences = 0;
  double frames_per_s = 0;  // rendering and writing speed
  std::vector<speech::Phone> phones;  // session time
};

// Progress and Festival lines go to stderr.
Expected<SimulateSummary> RunSimulateJob(const SimulateJob& job);

}  // namespace articula::cli
