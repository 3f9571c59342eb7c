// The virtual rig's ground truth beside a session (docs/FORMATS.md, "Ground
// truth"): per 3D frame the true depth field and per-pixel surface
// coordinates and labels; for the session the markers, articulation, head
// pose, phones and a truth.json index. Written into a scratch directory and
// renamed into place by Commit(), so a failed run leaves nothing behind.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include "pipeline/core/status.h"
#include "pipeline/sim/rig_simulator.h"
#include "pipeline/speech/phone_timeline.h"

namespace articula::cli {

class GroundTruthWriter {
 public:
  // `dir` must not exist or be empty.
  static Expected<std::unique_ptr<GroundTruthWriter>> Create(const std::string& dir);
  ~GroundTruthWriter();
  // A row of frames.csv and markers.csv; with `arrays` the per-pixel files too.
  Status Write(const sim::GroupTruth& truth, const sim::HeadModel& head, bool arrays);
  Status Commit(const std::vector<speech::Phone>& phones, const std::string& session, const std::string& codec,
                int pattern_count, double frame_rate_hz);

 private:
  GroundTruthWriter() = default;
  std::string dir_, scratch_;
  std::FILE* frames_ = nullptr;
  std::FILE* markers_ = nullptr;
  uint64_t written_ = 0, arrays_ = 0;
  bool committed_ = false;
};

}  // namespace articula::cli
