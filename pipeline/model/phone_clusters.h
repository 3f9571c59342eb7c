// One cluster per phone in the viseme space: the coordinates of every 3D
// frame labelled with that phone, summarised as count, mean and covariance,
// the phone's durations, and its core: the frames that show the phone's
// target rather than its transitions. For closures (/p b m/) the core is,
// per occurrence, the frame of smallest lip aperture, because their plain
// mean includes the release and is open; for other phones it is the
// middle third of each occurrence.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Dense>

#include "pipeline/core/status.h"

namespace articula::model {

struct LabelledFrame {
  Eigen::VectorXf coordinates;  // in the space (k)
  std::string phone;            // ARPAbet without stress (as the aligner names them), or SIL
  int occurrence = -1;          // which spoken instance of the phone (consecutive frames share one)
  double lip_aperture_mm = 0;   // used for closure phones' cores
};

struct PhoneClusterOptions {
  double frame_period_s = 0.025;                        // between 3D frames (40 Hz)
  std::vector<std::string> closures = {"P", "B", "M"};  // cored at the smallest aperture
};

struct PhoneCluster {
  std::string phone;
  int frames = 0, occurrences = 0, core_frames = 0;
  Eigen::VectorXd mean, core_mean;  // k
  Eigen::MatrixXd covariance;       // k x k (over all its frames; zero with one frame)
  double duration_mean_s = 0, duration_sd_s = 0, duration_min_s = 0, duration_max_s = 0;
  double aperture_mean_mm = 0, core_aperture_mean_mm = 0;
  std::vector<size_t> core;         // the core's frames: indices into the input
};

// Clusters in order of first appearance. Fails naming the frame when the
// coordinates' sizes differ or a frame has no phone or occurrence.
Expected<std::vector<PhoneCluster>> ClusterByPhone(const std::vector<LabelledFrame>& frames,
                                                   const PhoneClusterOptions& options = {});

}  // namespace articula::model
