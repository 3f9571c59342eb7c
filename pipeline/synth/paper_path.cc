#include "pipeline/synth/paper_path.h"

#include <algorithm>
#include <cmath>

namespace articula::synth {

ClusterIndex::ClusterIndex(const model::VisemeSpace& space) {
  for (const model::PhoneCluster& c : space.clusters) phones_.push_back(c.phone);
}

int ClusterIndex::Of(const std::string& phone) const {
  for (size_t i = 0; i < phones_.size(); ++i)
    if (phones_[i] == phone) return static_cast<int>(i);
  for (size_t i = 0; i < phones_.size(); ++i)
    if (phones_[i] == "SIL") return static_cast<int>(i);
  return -1;
}

Eigen::MatrixXf SlotMeans(const model::VisemeSpace& space, const std::vector<PhoneSlot>& slots) {
  const ClusterIndex index(space);
  const Eigen::Index k = space.components();
  Eigen::MatrixXf a = Eigen::MatrixXf::Zero(k, static_cast<Eigen::Index>(slots.size()));
  for (size_t i = 0; i < slots.size(); ++i) {
    const int c = index.Of(slots[i].phone);
    if (c >= 0) a.col(static_cast<Eigen::Index>(i)) = space.clusters[static_cast<size_t>(c)].mean.cast<float>();
  }
  return a;
}

Eigen::MatrixXf SlotsToFrames(const Eigen::MatrixXf& slots, double slot_s, double fps) {
  const Eigen::Index n = slots.cols();
  const double duration = static_cast<double>(n) * slot_s;
  const Eigen::Index frames = std::max<Eigen::Index>(1, static_cast<Eigen::Index>(std::ceil(duration * fps - 1e-9)));
  Eigen::MatrixXf out = Eigen::MatrixXf::Zero(slots.rows(), frames);
  Eigen::VectorXi count = Eigen::VectorXi::Zero(frames);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Index f = std::min<Eigen::Index>(frames - 1, static_cast<Eigen::Index>((static_cast<double>(i) + 0.5) * slot_s * fps));
    out.col(f) += slots.col(i);
    ++count[f];
  }
  for (Eigen::Index f = 0; f < frames; ++f) {
    if (count[f] > 0) {
      out.col(f) /= static_cast<float>(count[f]);
    } else if (f > 0) {
      out.col(f) = out.col(f - 1);  // fps above the slot rate: hold
    }
  }
  return out;
}

Eigen::MatrixXf PaperPath(const model::VisemeSpace& space, const std::vector<PhoneSlot>& slots, double fps,
                          double slot_s) {
  const Eigen::MatrixXf a = SlotMeans(space, slots);
  const Eigen::Index n = a.cols();
  Eigen::MatrixXf s(a.rows(), n);
  const auto at = [&](Eigen::Index i) { return a.col(std::clamp<Eigen::Index>(i, 0, n - 1)); };
  for (Eigen::Index i = 0; i < n; ++i) s.col(i) = 0.1f * at(i - 1) + 0.5f * at(i) + 0.3f * at(i + 1) + 0.1f * at(i + 3);
  return SlotsToFrames(s, slot_s, fps);
}

}  // namespace articula::synth
