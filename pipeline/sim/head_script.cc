#include "pipeline/sim/head_script.h"

#include <cmath>
#include <random>

#include <opencv2/calib3d.hpp>

namespace articula::sim {

bool HeadMotionOptions::IsValid(std::string* error) const {
  if (!(translation_mm >= 0 && translation_mm <= 20)) {
    *error = "head translation must be 0-20 mm";
    return false;
  }
  if (!(rotation_deg >= 0 && rotation_deg <= 10)) {
    *error = "head rotation must be 0-10 degrees";
    return false;
  }
  if (!(blink_gap_min_s > 0 && blink_gap_max_s >= blink_gap_min_s)) {
    *error = "blink gaps must be positive, min <= max";
    return false;
  }
  return true;
}

HeadScript::HeadScript(std::optional<speech::Coarticulation> speech, const HeadMotionOptions& motion, uint64_t seed)
    : speech_(std::move(speech)), motion_(motion) {
  std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ull + 0x51);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  // Each axis: three slow sinusoids (0.05-0.35 Hz, the sway of a seated
  // speaker) whose amplitudes sum to the axis's peak, so the peak is a bound
  // and the speed is at most 2 pi 0.35 Hz times it (6.6 mm/s, 3.3 deg/s).
  for (int a = 0; a < 6; ++a) {
    const double peak = a < 3 ? motion.translation_mm : motion.rotation_deg;
    double weights[3], total = 0;
    for (double& w : weights) total += (w = 0.3 + unit(rng));
    for (double w : weights)
      axes_[a].push_back({peak * w / total, 0.05 + 0.3 * unit(rng), 2 * M_PI * unit(rng)});
  }
  // Blinks over the first hour; the script is sampled wherever it is asked.
  for (double t = motion.blink_first_s; t < 3600;
       t += motion.blink_gap_min_s + (motion.blink_gap_max_s - motion.blink_gap_min_s) * unit(rng))
    blinks_.push_back(t);
}

double HeadScript::Sum(const std::vector<Wave>& waves, double t) const {
  double v = 0;
  for (const Wave& w : waves) v += w.amplitude * std::sin(2 * M_PI * w.frequency_hz * t + w.phase);
  return v;
}

double HeadScript::Blink(double t) const {
  const HeadMotionOptions& m = motion_;
  auto smooth = [](double u) { return u * u * (3 - 2 * u); };
  const auto next = std::upper_bound(blinks_.begin(), blinks_.end(), t);
  if (next == blinks_.begin()) return 0;
  const double dt = t - *(next - 1);
  if (dt < m.blink_close_s) return smooth(dt / m.blink_close_s);
  if (dt < m.blink_close_s + m.blink_hold_s) return 1;
  const double o = dt - m.blink_close_s - m.blink_hold_s;
  if (o < m.blink_open_s) return 1 - smooth(o / m.blink_open_s);
  return 0;
}

ScenePose HeadScript::At(double t) const {
  ScenePose p;
  if (speech_) p.head.articulation = speech_->At(t);
  p.head.blink = Blink(t);
  p.rotation_deg = cv::Vec3d(Sum(axes_[3], t), Sum(axes_[4], t), Sum(axes_[5], t));
  cv::Mat r;
  cv::Rodrigues(cv::Mat(p.rotation_deg * (M_PI / 180)), r);
  p.cam_from_head_rotation = cv::Matx33d(r);
  const cv::Vec3d shift(Sum(axes_[0], t), Sum(axes_[1], t), Sum(axes_[2], t));
  // x_cam = R (x_head - pivot) + pivot + rest + shift
  p.cam_from_head_translation_mm =
      motion_.rest_translation_mm + shift + motion_.pivot_mm - p.cam_from_head_rotation * motion_.pivot_mm;
  return p;
}

}  // namespace articula::sim
