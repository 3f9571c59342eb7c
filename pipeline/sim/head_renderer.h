// Fast rendering of the virtual rig's camera frames: the head (a height map
// placed in the camera frame) in front of a wall, lit by one projector
// pattern. The image formation is that of pattern_renderer.h (the reference,
// which ray-marches everything); this one is built for the rig's 200 frames
// per second: each camera ray meets the height field by Newton's method
// warm-started from the previous frame's depth, with a short look back along
// the ray for occluders (skipped where a slope bound proves none), misses
// end at a radial depth bound or a tile test, and shadows come from a
// projector-view depth map. TraceGeometry and the shadow map settle most
// warm-started rays in a vectorised single-precision row kernel
// (head_row_kernel.h) and take the rest on the exact double path.
// Render traces one frame exactly; the virtual rig instead traces the exact
// geometry once per pattern group (TraceGeometry) and renders the frames in
// between from two such instants (RenderBetween), all those of one pair of
// instants in one pass.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "pipeline/core/calibration.h"
#include "pipeline/sim/head_height_map.h"
#include "pipeline/sim/head_row_kernel.h"
#include "pipeline/sim/pattern_renderer.h"

namespace articula::sim {

struct HeadFrameScene {
  PlacedHead head;
  double wall_z_mm = 680, wall_albedo = 0.6;  // a wall facing the camera
};

// Ground truth of one instant on the pinhole grid of Kc (the grid of
// DepthField): points (camera frame, mm; the wall included), lit, edge and
// primitive (0 the wall, 1 the head), with the head's material and, on skin
// and lips, the material coordinates (the position on the neutral face, mm):
// the true correspondence between frames.
struct HeadTruth {
  GroundTruth truth;
  cv::Mat1b material;   // sim::Material, kNone on the wall
  cv::Mat2f surface_xy; // NaN off the skin and lips
  cv::Mat1f albedo;
};

// What every raw camera pixel sees at one instant: enough to shade any
// pattern (albedo * (ambient + gain * P(u, v))) and to give the ground truth.
struct FrameGeometry {
  cv::Mat4f shade;       // albedo; projector_gain * cos(incidence) / 255 where lit, else 0; u; v
  cv::Mat1f depth;       // z of the seen point, mm (the ray's z is 1: point = depth * ray)
  cv::Mat1b kind;        // material + 16 * lit: pixels of another kind are not interpolated
  cv::Mat2f surface_xy;  // material coordinates, NaN off skin and lips
  cv::Mat1f shadow;      // the projector-view head depth map of that instant
};

// A projector pattern ready for RenderBetween: whether all its rows are
// alike (every codec's stripes), and then its row as floats with the last
// value repeated once (the bilinear sample's clamp).
struct PreparedPattern {
  cv::Mat1b image;
  bool columns_only = false;
  std::vector<float> row;
  explicit PreparedPattern(const cv::Mat1b& pattern);
};

class HeadRenderer {
 public:
  HeadRenderer(const Calibration& calibration, const RenderOptions& options);

  // One camera frame of `pattern`; the noise is drawn from `seed`.
  void Render(const HeadFrameScene& scene, const cv::Mat1b& pattern, uint64_t seed, cv::Mat1b* image);
  // Noise-free linear intensities (before gamma) and per-pixel ray depth (mm
  // along z) of the last Render (not RenderBetween).
  const cv::Mat1f& clean() const { return clean_; }
  const cv::Mat1f& depth() const { return depth_; }
  // The scene's ground truth (independent of Render's warm starts).
  void RenderTruth(const HeadFrameScene& scene, HeadTruth* truth);

  // The exact geometry of `scene`, warm-started from the previous call's.
  void TraceGeometry(const HeadFrameScene& scene, FrameGeometry* out);
  // A frame a fraction w of the way from instant a to instant b, lit by
  // `pattern`. Where a pixel sees the same kind of surface at both instants
  // with depths within kMaxLerpDepthMm, its geometry is interpolated (the
  // motion is smooth over the 25 ms between them); elsewhere (a surface
  // edge passing) it is traced exactly in `scene`, the frame's own head,
  // under the nearer instant's projector shadows.
  static constexpr double kMaxLerpDepthMm = 3.0;
  void RenderBetween(const FrameGeometry& a, const FrameGeometry& b, double w, const HeadFrameScene& scene,
                     const PreparedPattern& pattern, uint64_t seed, cv::Mat1b* image);
  // Many frames between the same two instants in one pass over their
  // geometry (the pass is memory-bound; frames are computed alike). A frame
  // with trace_edges false takes the interpolation everywhere: at w 0 or 1
  // it is then the instant itself (a pattern group's reference frame).
  struct BetweenFrame {
    double w = 0;
    const HeadFrameScene* scene = nullptr;  // the frame's own head, for the exact traces
    const PreparedPattern* pattern = nullptr;
    uint64_t seed = 0;
    cv::Mat1b* image = nullptr;
    bool trace_edges = true;
  };
  void RenderBetween(const FrameGeometry& a, const FrameGeometry& b, const BetweenFrame* frames, int count);
  // Pixels RenderBetween traced exactly in its last call (all its frames).
  int64_t last_traced_pixels() const { return traced_; }
  // Pixels the last TraceGeometry settled in its single-precision row kernel
  // (head_row_kernel.h) rather than on the exact path.
  int64_t last_settled_pixels() const { return settled_; }
  // Whether the camera lens has no distortion (its raw grid is the pinhole grid).
  bool pinhole() const { return pinhole_; }
  // The ground truth of a geometry traced through a lens without distortion
  // (its raw grid is the pinhole grid).
  void TruthFromGeometry(const FrameGeometry& geometry, HeadTruth* truth) const;

 private:
  bool HitHead(const PlacedHead& head, const cv::Vec3d& o_h, const cv::Vec3d& d_h, double s_guess, double* s,
               cv::Vec3d* normal_h) const;
  void RenderShadowMap(const PlacedHead& head);
  struct PixelSurface {
    bool on_head = false, lit = false;
    cv::Vec3d point;            // camera frame
    double albedo = 0, cos_incidence = 0;
    double u = 0, v = 0;        // projector pixel
    Material material = Material::kNone;
    cv::Vec2d material_xy;
  };
  // What the camera ray d (camera frame) sees; *s_warm is the head hit
  // parameter of the previous frame (NaN for none), updated.
  // stop_on_wall: return as soon as the ray misses the head (on_head false).
  // The head's placement seen from the camera.
  struct Placement {
    cv::Matx33d head_from_cam;
    cv::Vec3d camera_in_head;
  };
  static Placement Place(const HeadFrameScene& scene);
  PixelSurface Trace(const HeadFrameScene& scene, const Placement& placement, const cv::Mat1f& shadow,
                     const cv::Vec3d& d, float* s_warm,
                     bool stop_on_wall = false) const;
  void BeginFrame(const HeadFrameScene& scene);  // placement_ and the shadow map
  RowKernelFrame KernelFrame(const HeadFrameScene& scene) const;  // after BeginFrame
  static void FillMapFrame(const HeightMap& map, RowKernelFrame* frame);  // its map part
  // One row of noise-free intensities to 8-bit pixels: gamma, noise, rounding.
  void Expose(const float* value, uint32_t row_state, int width, uint8_t* out) const;

  Calibration calibration_;
  RenderOptions options_;
  std::vector<cv::Vec3d> rays_;      // camera rays through the lens, z = 1
  std::vector<float> ray_x_, ray_y_; // the same in single precision
  std::vector<cv::Vec3d> pinhole_rays_;  // rays of the Kc grid (ground truth)
  cv::Mat1f truth_s_;                // warm starts of the ground truth's rays
  cv::Mat1f depth_, clean_;          // per camera pixel; depth_ warm-starts the next frame
  cv::Mat1f head_s_;                 // last head hit parameter, NaN for none
  cv::Mat1f shadow_;                 // projector-view head depth (z in projector frame), inf for none
  cv::Mat1f shadow_s_, shadow_s_prev_;  // warm starts: last two frames
  cv::Mat1f key_s_prev_;             // TraceGeometry's warm start before head_s_
  int shadow_scale_ = 4;             // projector pixels per shadow map pixel
  std::vector<float> gauss_;         // standard normal table
  cv::Vec3d projector_centre_;       // camera frame
  Placement placement_;              // of the frame Render, TraceGeometry or RenderTruth renders
  float read_var_ = 0, shot_ = 0;
  bool pinhole_ = false;             // no lens distortion
  struct WallPixel {                 // the wall through one raw pixel
    float depth = 0, u = 0, v = 0, gain = 0;
    int shadow_index = -1;           // -1: the projector cannot light it
  };
  std::vector<WallPixel> wall_;
  double wall_z_cached_ = -1;
  cv::Mat1f between_s_;              // warm starts of RenderBetween's exact traces
  int64_t traced_ = 0, settled_ = 0;
};

}  // namespace articula::sim
