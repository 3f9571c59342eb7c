// Renders projector patterns onto an analytic scene as the camera of a
// calibrated rig sees them, with the ground truth to score a reconstruction.
//
// Image formation per raw camera pixel (the lens's distorted grid): the ray
// through the pixel (undistorted with the camera's distortion) hits the scene
// at X with normal n and albedo rho. If the projector sees X (in front, inside
// its image, no surface between), it lights X with the pattern value P at X's
// projector coordinates (bilinear over projector pixels, i.e. a slightly
// defocused projector; projector distortion is not modelled, matching the
// triangulator which ignores kp). The camera reads
//   I = rho * (ambient + gain * cos(n, to projector) * P / 255)
// plus Gaussian noise of variance read_noise^2 + shot_noise * I, then
// rounding to 8 bits with clipping.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "pipeline/core/calibration.h"
#include "pipeline/sim/analytic_scene.h"

namespace articula::sim {

struct RenderOptions {
  // Exposure: white markers (albedo 0.95) under a full-white pattern reach
  // 0.95 (20 + 240) = 247 of 255, so nothing on the face clips.
  double ambient = 20.0;          // grey levels at albedo 1
  double projector_gain = 240.0;  // grey levels of a full-white pattern, albedo 1, normal incidence
  // A 200 Hz CMOS sensor at 8 bits: about 60 electrons per grey level (full
  // well ~15k e-), so Poisson shot noise has variance I / 60 levels^2; read
  // noise ~30 e- is 0.5 levels.
  double read_noise = 0.5;        // grey levels RMS
  double shot_noise = 1.0 / 60;   // variance per grey level of signal
  // Camera response I_out = 255 (I / 255)^(1 / gamma), applied before the
  // noise (the head renderer only). Machine-vision cameras used for
  // structured light run linear (1); a gamma curve bends the sinusoids and
  // shows up as periodic phase error.
  double gamma = 1.0;
  uint64_t seed = 1;
};

// Ground truth on the ideal pinhole grid of Kc, the grid of DepthField.
struct GroundTruth {
  cv::Mat3f points_mm;  // NaN where the ray hits nothing
  cv::Mat1b lit;        // 255 where the projector lights the point
  cv::Mat1b edge;       // 255 within 2 px of a depth discontinuity or a shadow border
  cv::Mat1i primitive;  // index of the surface hit, -1 for none
};

struct RenderedGroup {
  std::vector<cv::Mat1b> frames;
  GroundTruth truth;
};

// Fills gt->edge from points, lit and primitive: a change of surface, a depth
// step over 3 mm between 4-neighbours or a lit/unlit border, widened by 2 px.
void MarkEdges(GroundTruth* gt);

RenderedGroup RenderPatterns(const Scene& scene, const Calibration& calibration,
                             const std::vector<cv::Mat1b>& patterns, const RenderOptions& options);

// A projector pattern at continuous projector coordinates (bilinear over
// pixels, clamped at the border): the slightly defocused projector.
float SamplePattern(const cv::Mat1b& pattern, double u, double v);

// Variance (grey levels^2) of the camera noise at a noise-free intensity,
// before 8-bit rounding; tests use it to predict the decode noise.
double PixelVariance(const RenderOptions& options, double intensity);

}  // namespace articula::sim
