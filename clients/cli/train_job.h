// `articula train`: recorded sessions in, a viseme space out. Every 3D frame
// registered to one reference face (or registered files reused), each
// session's transcript aligned and its frames labelled, then the
// mouth-weighted PCA and the per-phone clusters (pipeline/model/trainer.h),
// written as one file (docs/FORMATS.md, "Viseme spaces").
#pragma once

#include <string>
#include <vector>

#include "pipeline/core/status.h"
#include "pipeline/model/trainer.h"
#include "pipeline/register/registration.h"

namespace articula::cli {

struct TrainJob {
  std::vector<std::string> sessions;
  std::string reference_session;   // empty: the first session
  int64_t reference_frame = 0;
  std::vector<std::string> registered;  // reuse these instead of registering
  std::string output;              // SPACE.mcap
  std::string gltf;                // optional SPACE.glb
  int gltf_components = 10;        // morph targets
  std::string pictures_dir;        // optional
  std::string visemes = "phones";  // the viseme table naming the clusters' classes
  model::TrainOptions options;
  reg::RegistrationOptions registration;
  bool quiet = false;
};

struct SessionTrained {
  std::string session;
  bool has_transcript = false;
  uint64_t frames = 0, registered = 0, in_speech = 0;
  std::vector<std::string> warnings;
};

struct TrainSummary {
  std::vector<SessionTrained> sessions;
  uint64_t frames = 0;                 // 3D frames in all sessions
  uint64_t without_transcript = 0;     // frames of sessions without one
  uint64_t registration_failed = 0;
  model::TrainCounts counts;           // the trainer's: used, outside speech, incomplete
  int components = 0;
  double explained = 0;                // weighted variance share of the kept components
  size_t clusters = 0, shape_vertices = 0;
  std::vector<std::string> pictures;   // written in --pictures DIR
  double register_s = 0, align_s = 0, train_s = 0, write_s = 0, wall_s = 0;
};

Expected<TrainSummary> RunTrain(const TrainJob& job);

}  // namespace articula::cli
