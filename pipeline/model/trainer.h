// The viseme space learned from registered sequences and the phone of each
// of their 3D frames (the paper's section 4): a first pass over the files
// takes every `pca_every`-th labelled frame as the PCA's sample and the
// common crop; the mouth-weighted PCA of the sample gives the basis; a
// second pass projects every labelled frame; the frames are clustered by
// phone. Memory holds the sample and the model, never all frames' shapes.
#pragma once

#include <functional>
#include <string>
#include <unordered_map>
#include <vector>

#include "pipeline/core/status.h"
#include "pipeline/model/mouth_weights.h"
#include "pipeline/model/phone_clusters.h"
#include "pipeline/model/viseme_space.h"
#include "pipeline/model/weighted_pca.h"

namespace articula::model {

struct TrainLabel {
  std::string phone;     // ARPAbet or SIL
  std::string viseme;    // its class name
  uint32_t occurrence = 0;  // which spoken phone, unique over all sessions
};
// One session's 3D frames inside aligned speech, by frame index; frames
// not listed are outside it and left out (counted).
using SessionLabels = std::unordered_map<uint64_t, TrainLabel>;

struct TrainSource {
  std::string registered;        // a registered sequence (`articula register`)
  std::vector<int> session_of;   // its session_index -> index into the labels; -1: a session left out
};

struct TrainOptions {
  int pca_every = 10;              // every Nth labelled frame goes into the PCA
  WeightedPcaOptions pca;          // components kept (50)
  std::string weights = "mouth";   // "mouth", "none" or a weight file (mouth_weights.h)
  MouthWeightOptions mouth;
  bool texture = false;            // a texture PCA beside the shape's
  PhoneClusterOptions clusters;
  // A frame whose crop vertices found no surface in more than this share
  // is left out (counted): its shape would be mostly the mean's.
  double max_missing_fraction = 0.01;
  bool IsValid(std::string* error) const;
};

struct TrainCounts {
  uint64_t registered = 0;      // registered frames read (of the second pass)
  uint64_t outside_speech = 0;  // not labelled: before, between or after the aligned speech
  uint64_t sessions_left_out = 0;  // frames of sessions mapped to -1 (no transcript)
  uint64_t incomplete = 0;      // too many crop vertices without surface
  uint64_t used = 0, pca_samples = 0;
  uint64_t missing_vertices = 0;  // over the used frames, filled with the mean
  std::vector<uint64_t> registered_per_session;  // by labels index: registered frames found
  double sample_ms = 0, pca_ms = 0, project_ms = 0, cluster_ms = 0;
};

// Called now and then with the stage ("sample", "pca", "project",
// "cluster"), frames done and the total known so far (0: unknown).
using TrainProgress = std::function<void(const std::string& stage, uint64_t done, uint64_t total)>;

// Fails naming the file: registered to another reference than the first,
// a session index without labels, no labelled frame, fewer than 2 samples.
Expected<VisemeSpace> TrainVisemeSpace(const std::vector<TrainSource>& sources, const std::vector<SessionLabels>& labels,
                                       const TrainOptions& options, TrainCounts* counts,
                                       const TrainProgress& progress = nullptr);

}  // namespace articula::model
