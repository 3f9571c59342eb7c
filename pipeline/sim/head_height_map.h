// The head sampled on a regular grid in head coordinates (depth, albedo,
// material and material coordinates per sample) and placed in the camera
// frame: a scene primitive the pattern renderer can ray-cast. Rays march
// along the height field and refine the first crossing by bisection.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "pipeline/sim/head_model.h"

namespace articula::sim {

struct HeightMap {
  double x0 = 0, y0 = 0, step_mm = 0.5;  // sample (r, c) is at (x0 + c step, y0 + r step)
  double inv_step_mm = 2;                 // 1 / step_mm (lookups multiply)
  cv::Mat1f z;                            // depth, NaN where there is no surface
  cv::Mat1f albedo;
  cv::Mat1b material;                     // sim::Material
  cv::Mat2f material_xy;
  float z_min = 0, z_max = 0;
  // Per 2 mm tile, the steepest slope |grad z| of any surface cell within
  // kSlopeReachMm of the tile: a Lipschitz bound renderers use to prove that
  // no nearer part of the surface hides a point (see HeadRenderer).
  static constexpr int kSlopeTile = 4;          // samples per tile side
  static constexpr double kSlopeReachMm = 12, kSlopeReachNearMm = 4;
  cv::Mat1f slope_bound, slope_bound_near;      // reach 12 mm, 4 mm
  // The bound over a reach of at least `reach_mm` (<= kSlopeReachMm).
  double SlopeBound(double x, double y, double reach_mm = kSlopeReachMm) const;
  // Per 1 mm tile, the nearest depth of the surface within one tile of it
  // (+inf where there is none): a ray still in front of that depth while it
  // crosses the tile cannot meet the surface there. The same per 4 mm tile
  // (coarse_min_z), for long strides where nothing is near.
  static constexpr int kDepthTile = 2, kCoarseDepthTile = 8;  // samples per tile side
  cv::Mat1f tile_min_z, coarse_min_z;
  float TileMinZ(double x, double y) const;
  float CoarseMinZ(double x, double y) const;
  // The nearest depth of the surface at or beyond each ellipse radius
  // rho = (x / HeadModel::kHalfWidth)^2 + (y / HeadModel::kHalfHeight)^2
  // (kRadialBins bins over [0, kRadialMax], beyond the map's corners; +inf
  // where there is none): the face recedes towards its outline, so rays
  // passing beside it are proven to miss without marching.
  static constexpr int kRadialBins = 96;
  static constexpr double kRadialMax = 2.25;
  std::array<float, kRadialBins> radial_min_z = NoRadialBound();  // -inf: no bound known
  static constexpr std::array<float, kRadialBins> NoRadialBound() {
    std::array<float, kRadialBins> a{};
    for (float& v : a) v = -std::numeric_limits<float>::infinity();
    return a;
  }
  float RadialMinZ(double rho) const {
    const int k = static_cast<int>(std::clamp(rho, 0.0, kRadialMax) * (kRadialBins / kRadialMax));
    return radial_min_z[std::min(k, kRadialBins - 1)];
  }

  float TileValue(const cv::Mat1f& table, int samples, double x, double y, float outside) const;

  // Bilinear depth at (x, y); false outside the map or next to a hole.
  bool Depth(double x, double y, double* z_out) const;
  // The same with the bilinear patch's gradient (dz/dx, dz/dy).
  bool DepthAndGradient(double x, double y, double* z_out, double* zx, double* zy) const;
  // Unit surface normal (head frame, pointing at the camera side, -z) of the
  // bilinear surface at (x, y); (0, 0, -1) off the map.
  cv::Vec3d Normal(double x, double y) const;
  // Nearest sample's albedo and material.
  void Surface(double x, double y, double* albedo, Material* material, cv::Vec2d* material_xy) const;
};

// The lookups renderers make per ray step, inline.
inline bool HeightMap::DepthAndGradient(double x, double y, double* out, double* zx, double* zy) const {
  const double fc = (x - x0) * inv_step_mm, fr = (y - y0) * inv_step_mm;
  if (!(fc >= 0 && fr >= 0 && fc < z.cols - 1 && fr < z.rows - 1)) return false;
  const int c = static_cast<int>(fc), r = static_cast<int>(fr);
  const double u = fc - c, v = fr - r;
  const float a = z(r, c), b = z(r, c + 1), cc = z(r + 1, c), d = z(r + 1, c + 1);
  if (std::isnan(a) || std::isnan(b) || std::isnan(cc) || std::isnan(d)) return false;
  *out = (1 - v) * ((1 - u) * a + u * b) + v * ((1 - u) * cc + u * d);
  *zx = ((1 - v) * (b - a) + v * (d - cc)) * inv_step_mm;
  *zy = ((1 - u) * (cc - a) + u * (d - b)) * inv_step_mm;
  return true;
}

// The value of per-tile `table` (tiles of `samples` samples a side) at
// (x, y); `outside` beyond it.
inline float HeightMap::TileValue(const cv::Mat1f& table, int samples, double x, double y, float outside) const {
  const double inv_tile = inv_step_mm / samples;
  const int c = static_cast<int>(std::floor((x - x0) * inv_tile));
  const int r = static_cast<int>(std::floor((y - y0) * inv_tile));
  if (c < 0 || r < 0 || c >= table.cols || r >= table.rows) return outside;
  return table(r, c);
}

inline float HeightMap::TileMinZ(double x, double y) const {
  return TileValue(tile_min_z, kDepthTile, x, y, std::numeric_limits<float>::infinity());
}

inline float HeightMap::CoarseMinZ(double x, double y) const {
  return TileValue(coarse_min_z, kCoarseDepthTile, x, y, std::numeric_limits<float>::infinity());
}

inline double HeightMap::SlopeBound(double x, double y, double reach_mm) const {
  return TileValue(reach_mm <= kSlopeReachNearMm ? slope_bound_near : slope_bound, kSlopeTile, x, y,
                   std::numeric_limits<float>::infinity());
}

inline void HeightMap::Surface(double x, double y, double* a, Material* m, cv::Vec2d* xy) const {
  // Nearest sample (the clamp keeps the +0.5 truncation a rounding).
  const int c = std::clamp(static_cast<int>(std::max((x - x0) * inv_step_mm + 0.5, 0.0)), 0, z.cols - 1);
  const int r = std::clamp(static_cast<int>(std::max((y - y0) * inv_step_mm + 0.5, 0.0)), 0, z.rows - 1);
  *a = albedo(r, c);
  *m = static_cast<Material>(material(r, c));
  *xy = cv::Vec2d(material_xy(r, c)[0], material_xy(r, c)[1]);
}

// Samples the head at `step_mm` (row-parallel).
std::shared_ptr<const HeightMap> BuildHeightMap(const HeadModel& head, const HeadPose& pose, double step_mm = 0.5);

// The same, many times: rows above HeadModel::kStaticBelowY do not move with
// speech, so they are sampled once (eyes open) and copied; only the lower
// face, and the eye band while the lids move, are sampled again per pose.
class HeightMapBuilder {
 public:
  explicit HeightMapBuilder(const HeadModel& head, double step_mm = 0.5);
  std::shared_ptr<const HeightMap> Build(const HeadPose& pose) const;

 private:
  const HeadModel& head_;
  std::shared_ptr<const HeightMap> neutral_;  // eyes open, rest articulation
  // Maps handed out earlier and no longer used by anyone are refilled
  // rather than reallocated (fresh 2 MB buffers cost page faults).
  mutable std::vector<std::shared_ptr<HeightMap>> pool_;
  int first_moving_row_ = 0, eye_rows_[2] = {0, 0};
};

// The surface between two poses' maps of the same grid, a fraction w of
// the way from a to b: depth, albedo and material coordinates interpolated
// where both samples are the same material, the nearer pose's sample where
// they differ (a lip margin passing over the sample). Its slope bounds are
// infinite (unknown) and its nearest depths per tile those of a and b.
std::shared_ptr<const HeightMap> LerpHeightMap(const HeightMap& a, const HeightMap& b, double w);
// The same into *out, reusing its buffers (no allocation in steady state).
void LerpHeightMap(const HeightMap& a, const HeightMap& b, double w, HeightMap* out);
// Several fractions at once (one pass over a and b): maps[k] at ws[k].
void LerpHeightMaps(const HeightMap& a, const HeightMap& b, const double* ws, HeightMap* const* maps, int count);

// The head placed in the camera frame: x_cam = R * x_head + t.
struct PlacedHead {
  std::shared_ptr<const HeightMap> map;
  cv::Matx33d cam_from_head_rotation = cv::Matx33d::eye();
  cv::Vec3d cam_from_head_translation_mm = cv::Vec3d(0, 0, 480);
  // First hit of o + s d with s in (s_min, s_max), camera frame.
  bool Intersect(const cv::Vec3d& o, const cv::Vec3d& d, double s_min, double s_max, double* s_hit,
                 cv::Vec3d* normal_cam, double* albedo) const;
};

}  // namespace articula::sim
