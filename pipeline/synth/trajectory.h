// The default synthesis: a path through the viseme space that stays near
// each phone's target where the space says the phone is tight and lets
// its neighbours shape it where the phone is loose. Per 10 ms slot i and
// component j it minimises
//   sum_i w_ij (a_ij - m_ij)^2 + lambda sum_i (a_(i-1)j - 2 a_ij + a_(i+1)j)^2 / var_j
// where m is the phone's core mean (the target, not its transitions), w
// its inverse within-cluster variance (floored) shaped over the phone's
// slots (full in the middle third, less at the edges), and var_j the
// component's variance. Closures (/p b m/) are pinned in their middle to
// their core, where the lips meet: the paper's means never close, as they
// include the release. Each component is one banded linear system (Eigen's
// sparse Cholesky), so 10 s of speech solve in milliseconds.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "pipeline/core/status.h"
#include "pipeline/model/viseme_space.h"
#include "pipeline/synth/phone_slots.h"

namespace articula::synth {

struct TrajectoryOptions {
  double smoothness = 40;          // lambda: the second difference's weight, per slot, whitened
  double variance_floor = 0.05;    // of each component's variance, added to the cluster's
  double edge_weight = 0.3;        // a phone's first and last thirds, relative to its middle
  double closure_weight = 30;      // a closure's middle slots, times an ordinary target's
  double closure_span = 0.5;       // the middle share of a closure's slots that is pinned
  double unknown_weight = 0.05;    // a phone without a cluster: pulled this weakly to the mean face
  std::vector<std::string> closures = {"P", "B", "M"};
  bool IsValid(std::string* error) const;
};

// Slot coordinates, k x slots.
Expected<Eigen::MatrixXf> TrajectorySlots(const model::VisemeSpace& space, const std::vector<PhoneSlot>& slots,
                                          const TrajectoryOptions& options = {});

// The path at `fps` (slots averaged per frame, as the paper's): k x frames.
Expected<Eigen::MatrixXf> TrajectoryPath(const model::VisemeSpace& space, const std::vector<PhoneSlot>& slots,
                                         double fps, const TrajectoryOptions& options = {}, double slot_s = 0.01);

}  // namespace articula::synth
