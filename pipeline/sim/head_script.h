// The talking head's script over time: what the virtual rig films at each
// instant. Speech gives the articulation (speech/coarticulation.h); on top
// come blinks every few seconds and a small rigid head motion (a few mm,
// 1-2 degrees), both drawn from a seed.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "pipeline/core/status.h"
#include "pipeline/sim/head_model.h"
#include "pipeline/speech/coarticulation.h"

namespace articula::sim {

struct HeadMotionOptions {
  double translation_mm = 3;     // peak excursion along each axis
  double rotation_deg = 1.5;     // peak rotation about each axis
  double blink_first_s = 0.6;    // the first blink
  double blink_gap_min_s = 2, blink_gap_max_s = 6;  // then one every few seconds
  double blink_close_s = 0.07, blink_hold_s = 0.03, blink_open_s = 0.15;
  // Where the head rests: cam_from_head translation (the face's front plane
  // 520 mm from the camera, the nose tip near the rig's 500 mm convergence).
  cv::Vec3d rest_translation_mm = cv::Vec3d(0, 0, 520);
  // The head turns about a point behind the face (head coordinates, mm).
  cv::Vec3d pivot_mm = cv::Vec3d(0, 40, 100);
  bool IsValid(std::string* error) const;
};

// The pose of everything at one instant.
struct ScenePose {
  HeadPose head;  // articulation and blink
  cv::Matx33d cam_from_head_rotation = cv::Matx33d::eye();
  cv::Vec3d cam_from_head_translation_mm;
  cv::Vec3d rotation_deg;  // the rotation vector of cam_from_head_rotation, degrees
};

class HeadScript {
 public:
  // `speech` may be null (a silent face). Motion is drawn from `seed`.
  HeadScript(std::optional<speech::Coarticulation> speech, const HeadMotionOptions& motion, uint64_t seed);
  ScenePose At(double t_s) const;
  double Blink(double t_s) const;
  const std::vector<double>& blink_starts_s() const { return blinks_; }
  const speech::Coarticulation* speech() const { return speech_ ? &*speech_ : nullptr; }

 private:
  struct Wave {
    double amplitude, frequency_hz, phase;
  };
  double Sum(const std::vector<Wave>& waves, double t) const;
  std::optional<speech::Coarticulation> speech_;
  HeadMotionOptions motion_;
  std::vector<Wave> axes_[6];  // tx ty tz rx ry rz
  std::vector<double> blinks_;
};

}  // namespace articula::sim
