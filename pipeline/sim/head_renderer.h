// Fast rendering of the virtual rig's camera frames: the head (a height map
// placed in the camera frame) in front of a wall, lit by one projector
// pattern. The image formation is that of pattern_renderer.h (the reference,
// which ray-marches everything); this one is built for the rig's 200 frames
// per second: each camera ray meets the height field by Newton's method
// warm-started from the previous frame's depth, with a short look back along
// the ray for occluders, and shadows come from a projector-view depth map.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "pipeline/core/calibration.h"
#include "pipeline/sim/head_height_map.h"
#include "pipeline/sim/pattern_renderer.h"

namespace articula::sim {

struct HeadFrameScene {
  PlacedHead head;
  double wall_z_mm = 680, wall_albedo = 0.6;  // a wall facing the camera
};

class HeadRenderer {
 public:
  HeadRenderer(const Calibration& calibration, const RenderOptions& options);

  // One camera frame of `pattern`; the noise is drawn from `seed`.
  void Render(const HeadFrameScene& scene, const cv::Mat1b& pattern, uint64_t seed, cv::Mat1b* image);
  // Noise-free intensities and per-pixel ray depth (mm along z) of the last frame.
  const cv::Mat1f& clean() const { return clean_; }
  const cv::Mat1f& depth() const { return depth_; }

 private:
  bool HitHead(const PlacedHead& head, const cv::Vec3d& o_h, const cv::Vec3d& d_h, double s_guess, double* s,
               cv::Vec3d* normal_h) const;
  void RenderShadowMap(const PlacedHead& head);

  Calibration calibration_;
  RenderOptions options_;
  std::vector<cv::Vec3d> rays_;      // camera rays through the lens, z = 1
  cv::Mat1f depth_, clean_;          // per camera pixel; depth_ warm-starts the next frame
  cv::Mat1f head_s_;                 // last head hit parameter, NaN for none
  cv::Mat1f shadow_;                 // projector-view head depth (z in projector frame), inf for none
  cv::Mat1f shadow_s_;
  int shadow_scale_ = 4;             // projector pixels per shadow map pixel
  std::vector<float> gauss_;         // standard normal table
};

}  // namespace articula::sim
