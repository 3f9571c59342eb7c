// The paper's synthesis (its section 5), kept as the baseline: per 10 ms
// slot the mean coordinates a_i of its phone's cluster, smoothed as
//   a'_i = 0.1 a_(i-1) + 0.5 a_i + 0.3 a_(i+1) + 0.1 a_(i+3)
// (indices clamped at the ends), then the slots of each output frame
// averaged (at 25 fps, 4 slots: its motion blur).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "pipeline/model/viseme_space.h"
#include "pipeline/synth/phone_slots.h"

namespace articula::synth {

// The cluster of each phone name, and what a phone the space never saw
// gets: the SIL cluster's, or the mean face.
class ClusterIndex {
 public:
  explicit ClusterIndex(const model::VisemeSpace& space);
  int Of(const std::string& phone) const;  // -1: none
 private:
  std::vector<std::string> phones_;
};

// Slot coordinates (k x slots) before smoothing: the cluster means.
Eigen::MatrixXf SlotMeans(const model::VisemeSpace& space, const std::vector<PhoneSlot>& slots);

// Frames at `fps` from slots of `slot_s`: frame f averages the slots whose
// middles fall in [f / fps, (f + 1) / fps). k x frames.
Eigen::MatrixXf SlotsToFrames(const Eigen::MatrixXf& slots, double slot_s, double fps);

// The paper's path: k x frames at `fps`.
Eigen::MatrixXf PaperPath(const model::VisemeSpace& space, const std::vector<PhoneSlot>& slots, double fps,
                          double slot_s = 0.01);

}  // namespace articula::synth
