#include "pipeline/model/phone_clusters.h"

#include <algorithm>
#include <cmath>
#include <map>

namespace articula::model {

namespace {

struct Occurrence {
  std::vector<size_t> frames;  // indices into the input, in order
};

}  // namespace

Expected<std::vector<PhoneCluster>> ClusterByPhone(const std::vector<LabelledFrame>& frames,
                                                   const PhoneClusterOptions& options) {
  if (frames.empty()) return std::vector<PhoneCluster>();
  const Eigen::Index k = frames.front().coordinates.size();
  std::vector<std::string> order;
  std::map<std::string, std::map<int, Occurrence>> by_phone;
  for (size_t i = 0; i < frames.size(); ++i) {
    const LabelledFrame& f = frames[i];
    if (f.coordinates.size() != k)
      return Status::Error("phone clusters: frame " + std::to_string(i) + " has " +
                           std::to_string(f.coordinates.size()) + " coordinates, the first has " + std::to_string(k));
    if (f.phone.empty() || f.occurrence < 0)
      return Status::Error("phone clusters: frame " + std::to_string(i) + " has no phone or occurrence");
    if (!by_phone.count(f.phone)) order.push_back(f.phone);
    by_phone[f.phone][f.occurrence].frames.push_back(i);
  }
  std::vector<PhoneCluster> out;
  for (const std::string& phone : order) {
    const auto& occurrences = by_phone[phone];
    const bool closure = std::find(options.closures.begin(), options.closures.end(), phone) != options.closures.end();
    PhoneCluster c;
    c.phone = phone;
    c.occurrences = static_cast<int>(occurrences.size());
    c.mean = Eigen::VectorXd::Zero(k);
    c.core_mean = Eigen::VectorXd::Zero(k);
    std::vector<double> durations;
    std::vector<size_t> all, core;
    for (const auto& [id, occ] : occurrences) {
      const size_t n = occ.frames.size();
      durations.push_back(static_cast<double>(n) * options.frame_period_s);
      all.insert(all.end(), occ.frames.begin(), occ.frames.end());
      if (closure) {
        core.push_back(*std::min_element(occ.frames.begin(), occ.frames.end(), [&](size_t a, size_t b) {
          return frames[a].lip_aperture_mm < frames[b].lip_aperture_mm;
        }));
      } else {
        // The middle third, at least the middle frame.
        const size_t from = n / 3, to = std::max(from + 1, n - n / 3);
        core.insert(core.end(), occ.frames.begin() + static_cast<std::ptrdiff_t>(from),
                    occ.frames.begin() + static_cast<std::ptrdiff_t>(to));
      }
    }
    c.frames = static_cast<int>(all.size());
    c.core_frames = static_cast<int>(core.size());
    c.core = core;
    for (size_t i : all) {
      c.mean += frames[i].coordinates.cast<double>();
      c.aperture_mean_mm += frames[i].lip_aperture_mm;
    }
    c.mean /= static_cast<double>(all.size());
    c.aperture_mean_mm /= static_cast<double>(all.size());
    for (size_t i : core) {
      c.core_mean += frames[i].coordinates.cast<double>();
      c.core_aperture_mean_mm += frames[i].lip_aperture_mm;
    }
    c.core_mean /= static_cast<double>(core.size());
    c.core_aperture_mean_mm /= static_cast<double>(core.size());
    c.covariance = Eigen::MatrixXd::Zero(k, k);
    if (all.size() > 1) {
      for (size_t i : all) {
        const Eigen::VectorXd d = frames[i].coordinates.cast<double>() - c.mean;
        c.covariance += d * d.transpose();
      }
      c.covariance /= static_cast<double>(all.size() - 1);
    }
    double sum = 0, sum2 = 0;
    for (double d : durations) {
      sum += d;
      sum2 += d * d;
    }
    const double m = sum / static_cast<double>(durations.size());
    c.duration_mean_s = m;
    c.duration_sd_s = durations.size() > 1
                          ? std::sqrt(std::max(0.0, (sum2 - static_cast<double>(durations.size()) * m * m) /
                                                        static_cast<double>(durations.size() - 1)))
                          : 0.0;
    c.duration_min_s = *std::min_element(durations.begin(), durations.end());
    c.duration_max_s = *std::max_element(durations.begin(), durations.end());
    out.push_back(std::move(c));
  }
  return out;
}

}  // namespace articula::model
