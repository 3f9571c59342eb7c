#include "pipeline/sim/head_height_map.h"

#include <cmath>
#include <vector>
#include <cstring>
#include <limits>

#include <opencv2/imgproc.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace articula::sim {

bool HeightMap::Depth(double x, double y, double* out) const {
  double zx = 0, zy = 0;
  return DepthAndGradient(x, y, out, &zx, &zy);
}

cv::Vec3d HeightMap::Normal(double x, double y) const {
  double z = 0, zx = 0, zy = 0;
  if (DepthAndGradient(x, y, &z, &zx, &zy)) return cv::normalize(cv::Vec3d(zx, zy, -1.0));
  return cv::Vec3d(0, 0, -1);
}

namespace {

std::shared_ptr<HeightMap> EmptyMap(double step) {
  auto map = std::make_shared<HeightMap>();
  map->step_mm = step;
  map->inv_step_mm = 1.0 / step;
  map->x0 = -HeadModel::kHalfWidth - 2;
  map->y0 = -HeadModel::kHalfHeight - 2;
  const int cols = static_cast<int>(std::ceil(2 * (HeadModel::kHalfWidth + 2) / step)) + 1;
  const int rows = static_cast<int>(std::ceil(2 * (HeadModel::kHalfHeight + 2) / step)) + 1;
  map->z.create(rows, cols);
  map->albedo.create(rows, cols);
  map->material.create(rows, cols);
  map->material_xy.create(rows, cols);
  return map;
}

// Samples rows [r0, r1) of `map` (row-parallel). The mouth line depends on x
// only; each sample's inversion starts from its left neighbour's answer.
void SampleRows(const HeadModel& head, const HeadPose& pose, int r0, int r1, HeightMap* map) {
  const int cols = map->z.cols;
  const double step = map->step_mm;
  std::vector<double> mouth_x(static_cast<size_t>(cols));
  for (int c = 0; c < cols; ++c) mouth_x[c] = head.MouthLineX(map->x0 + c * step, pose);
  tbb::parallel_for(tbb::blocked_range<int>(r0, r1), [&](const tbb::blocked_range<int>& range) {
    for (int r = range.begin(); r != range.end(); ++r) {
      // The inversion's start: the last two skin samples' answers
      // extrapolated (the map varies smoothly along a row), so that the
      // fixed-point iteration mostly ends in a step or two.
      cv::Vec2d guess, last;
      int run = 0;  // consecutive skin samples just before this one
      for (int c = 0; c < cols; ++c) {
        const double x = map->x0 + c * step, y = map->y0 + r * step;
        const SurfacePoint s = head.At(x, y, pose, mouth_x[c], run > 0 ? &guess : nullptr);
        const bool skin = s.hit && s.material != Material::kTeeth && s.material != Material::kTongue &&
                          s.material != Material::kCavity;
        run = skin ? run + 1 : 0;
        if (skin) guess = run > 1 ? 2 * s.material_xy - last : s.material_xy + cv::Vec2d(step, 0);
        last = s.material_xy;
        map->z(r, c) = s.hit ? static_cast<float>(s.z_mm) : std::numeric_limits<float>::quiet_NaN();
        map->albedo(r, c) = static_cast<float>(s.albedo);
        map->material(r, c) = static_cast<uint8_t>(s.material);
        map->material_xy(r, c) = cv::Vec2f(static_cast<float>(s.material_xy[0]), static_cast<float>(s.material_xy[1]));
      }
    }
  });
}

// A deep copy into dst's own buffers (reused when their size matches).
void CopyInto(const HeightMap& src, HeightMap* dst) {
  dst->x0 = src.x0;
  dst->y0 = src.y0;
  dst->step_mm = src.step_mm;
  dst->inv_step_mm = src.inv_step_mm;
  dst->z_min = src.z_min;
  dst->z_max = src.z_max;
  dst->radial_min_z = src.radial_min_z;
  src.z.copyTo(dst->z);
  src.albedo.copyTo(dst->albedo);
  src.material.copyTo(dst->material);
  src.material_xy.copyTo(dst->material_xy);
}

// Depth range and slope bounds of a sampled map.
void UpdateRange(HeightMap* map) {
  map->slope_bound.release();  // never write into buffers another map shares
  map->slope_bound_near.release();
  map->tile_min_z.release();
  map->coarse_min_z.release();
  double lo = 0, hi = 0;
  cv::Mat1b finite = map->z == map->z;  // NaN != NaN
  cv::minMaxLoc(map->z, &lo, &hi, nullptr, nullptr, finite);
  map->z_min = static_cast<float>(lo);
  map->z_max = static_cast<float>(hi);
  // Within a bilinear cell |grad z| is at most the hypotenuse of its
  // steepest x and y edges; a cell with a hole is not surface.
  const int t = HeightMap::kSlopeTile;
  const int tiles_c = (map->z.cols - 1 + t - 1) / t, tiles_r = (map->z.rows - 1 + t - 1) / t;
  cv::Mat1f tile(tiles_r, tiles_c, 0.0f);
  // Depth tiles are finer (a ray is tested against the nearest depth within
  // one tile of it, and the face's edge is steep); kSlopeTile is a multiple
  // of kDepthTile, so each task below writes its own rows of both.
  constexpr int td = HeightMap::kDepthTile;
  static_assert(HeightMap::kSlopeTile % HeightMap::kDepthTile == 0);
  cv::Mat1f near((map->z.rows - 1 + td - 1) / td, (map->z.cols - 1 + td - 1) / td,
                 std::numeric_limits<float>::infinity());
  const float inv = static_cast<float>(1.0 / map->step_mm);
  tbb::parallel_for(tbb::blocked_range<int>(0, tiles_r), [&](const tbb::blocked_range<int>& range) {
    for (int tr = range.begin(); tr != range.end(); ++tr)
      for (int r = tr * t; r < std::min((tr + 1) * t, map->z.rows - 1); ++r) {
        const float* z0 = map->z.ptr<float>(r);
        const float* z1 = map->z.ptr<float>(r + 1);
        float* out = tile.ptr<float>(tr);
        float* nearest = near.ptr<float>(r / td);
        for (int c = 0; c + 1 < map->z.cols; ++c) {
          const float gx = std::max(std::abs(z0[c + 1] - z0[c]), std::abs(z1[c + 1] - z1[c]));
          const float gy = std::max(std::abs(z1[c] - z0[c]), std::abs(z1[c + 1] - z0[c + 1]));
          const float g = std::sqrt(gx * gx + gy * gy) * inv;  // NaN next to a hole: ignored by the max
          if (g > out[c / t]) out[c / t] = g;
          // The cell's surface is no nearer than its nearest corner (bilinear).
          const float m = std::min(std::min(z0[c], z0[c + 1]), std::min(z1[c], z1[c + 1]));
          if (m < nearest[c / td]) nearest[c / td] = m;  // NaN: not surface
        }
      }
  });
  constexpr int kc = HeightMap::kCoarseDepthTile / HeightMap::kDepthTile;
  static_assert(HeightMap::kCoarseDepthTile % HeightMap::kDepthTile == 0);
  cv::Mat1f coarse((near.rows + kc - 1) / kc, (near.cols + kc - 1) / kc, std::numeric_limits<float>::infinity());
  for (int r = 0; r < near.rows; ++r)
    for (int c = 0; c < near.cols; ++c)
      if (near(r, c) < coarse(r / kc, c / kc)) coarse(r / kc, c / kc) = near(r, c);
  cv::erode(coarse, map->coarse_min_z, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)), cv::Point(-1, -1), 1,
            cv::BORDER_CONSTANT, cv::Scalar(std::numeric_limits<float>::infinity()));
  // Radial bounds: a surface point at radius rho lies in a cell whose
  // corners are within a step of it in x and y, so the corner radius taken
  // a step further out (rho_hi) is at least rho; each sample's depth then
  // bounds every bin up to its rho_hi's (the suffix minimum below).
  {
    constexpr int kb = HeightMap::kRadialBins;
    std::vector<float> row_min(static_cast<size_t>(map->z.rows) * kb, std::numeric_limits<float>::infinity());
    const double ax = 1.0 / HeadModel::kHalfWidth, ay = 1.0 / HeadModel::kHalfHeight;
    tbb::parallel_for(tbb::blocked_range<int>(0, map->z.rows), [&](const tbb::blocked_range<int>& range) {
      for (int r = range.begin(); r != range.end(); ++r) {
        const float* zr = map->z.ptr<float>(r);
        float* bins = &row_min[static_cast<size_t>(r) * kb];
        const double y = (std::abs(map->y0 + r * map->step_mm) + map->step_mm) * ay;
        for (int c = 0; c < map->z.cols; ++c) {
          if (std::isnan(zr[c])) continue;
          const double x = (std::abs(map->x0 + c * map->step_mm) + map->step_mm) * ax;
          const double rho = std::min(x * x + y * y, HeightMap::kRadialMax);
          const int k = std::min(static_cast<int>(rho * (kb / HeightMap::kRadialMax)), kb - 1);
          if (zr[c] < bins[k]) bins[k] = zr[c];
        }
      }
    });
    map->radial_min_z.fill(std::numeric_limits<float>::infinity());
    for (int r = 0; r < map->z.rows; ++r)
      for (int k = 0; k < kb; ++k)
        map->radial_min_z[k] = std::min(map->radial_min_z[k], row_min[static_cast<size_t>(r) * kb + k]);
    for (int k = kb - 2; k >= 0; --k) map->radial_min_z[k] = std::min(map->radial_min_z[k], map->radial_min_z[k + 1]);
  }
  cv::erode(near, map->tile_min_z, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)), cv::Point(-1, -1), 1,
            cv::BORDER_CONSTANT, cv::Scalar(std::numeric_limits<float>::infinity()));
  for (const auto& [reach_mm, out] : {std::pair<double, cv::Mat1f*>{HeightMap::kSlopeReachMm, &map->slope_bound},
                                      {HeightMap::kSlopeReachNearMm, &map->slope_bound_near}}) {
    const int reach = static_cast<int>(std::ceil(reach_mm / (map->step_mm * t)));
    cv::dilate(tile, *out, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * reach + 1, 2 * reach + 1)));
  }
}

}  // namespace

std::shared_ptr<const HeightMap> BuildHeightMap(const HeadModel& head, const HeadPose& pose, double step) {
  auto map = EmptyMap(step);
  SampleRows(head, pose, 0, map->z.rows, map.get());
  UpdateRange(map.get());
  return map;
}

HeightMapBuilder::HeightMapBuilder(const HeadModel& head, double step) : head_(head) {
  neutral_ = BuildHeightMap(head, HeadPose(), step);
  const auto row = [&](double y) {
    return std::clamp(static_cast<int>(std::floor((y - neutral_->y0) / step)), 0, neutral_->z.rows);
  };
  first_moving_row_ = row(HeadModel::kStaticBelowY);
  eye_rows_[0] = row(HeadModel::kEyeBandTop);
  eye_rows_[1] = std::min(row(HeadModel::kEyeBandBottom) + 1, first_moving_row_);
}

std::shared_ptr<const HeightMap> HeightMapBuilder::Build(const HeadPose& pose) const {
  std::shared_ptr<HeightMap> map;
  for (const auto& m : pool_)
    if (m.use_count() == 1) map = m;
  if (!map) {
    map = std::make_shared<HeightMap>();
    if (pool_.size() < 8) pool_.push_back(map);
  }
  CopyInto(*neutral_, map.get());
  if (pose.blink > 0) SampleRows(head_, pose, eye_rows_[0], eye_rows_[1], map.get());
  SampleRows(head_, pose, first_moving_row_, map->z.rows, map.get());
  UpdateRange(map.get());
  return map;
}

std::shared_ptr<const HeightMap> LerpHeightMap(const HeightMap& a, const HeightMap& b, double w) {
  auto map = std::make_shared<HeightMap>();
  LerpHeightMap(a, b, w, map.get());
  return map;
}

void LerpHeightMap(const HeightMap& a, const HeightMap& b, double w, HeightMap* map) { LerpHeightMaps(a, b, &w, &map, 1); }

void LerpHeightMaps(const HeightMap& a, const HeightMap& b, const double* ws, HeightMap* const* maps, int count) {
  for (int k = 0; k < count; ++k) {
    HeightMap* map = maps[k];
    map->x0 = a.x0;
    map->y0 = a.y0;
    map->step_mm = a.step_mm;
    map->inv_step_mm = a.inv_step_mm;
    map->z.create(a.z.size());
    map->albedo.create(a.z.size());
    map->material.create(a.z.size());
    map->material_xy.create(a.z.size());
  }
  const size_t row_z = a.z.cols * sizeof(float), row_m = a.z.cols;
  tbb::parallel_for(tbb::blocked_range<int>(0, a.z.rows), [&](const tbb::blocked_range<int>& range) {
    for (int r = range.begin(); r != range.end(); ++r) {
      // Rows the articulation does not move are the same in both: copied.
      if (std::memcmp(a.z.ptr(r), b.z.ptr(r), row_z) == 0 && std::memcmp(a.material.ptr(r), b.material.ptr(r), row_m) == 0 &&
          std::memcmp(a.albedo.ptr(r), b.albedo.ptr(r), row_z) == 0 &&
          std::memcmp(a.material_xy.ptr(r), b.material_xy.ptr(r), 2 * row_z) == 0) {
        for (int k = 0; k < count; ++k) {
          HeightMap* map = maps[k];
          std::memcpy(map->z.ptr(r), a.z.ptr(r), row_z);
          std::memcpy(map->albedo.ptr(r), a.albedo.ptr(r), row_z);
          std::memcpy(map->material.ptr(r), a.material.ptr(r), row_m);
          std::memcpy(map->material_xy.ptr(r), a.material_xy.ptr(r), 2 * row_z);
        }
        continue;
      }
      for (int k = 0; k < count; ++k) {
        HeightMap* map = maps[k];
        const float wf = static_cast<float>(ws[k]), vf = 1 - wf;
        const HeightMap& nearer = ws[k] >= 0.5 ? b : a;
        for (int c = 0; c < a.z.cols; ++c) {
          const bool same = a.material(r, c) == b.material(r, c) && !std::isnan(a.z(r, c)) && !std::isnan(b.z(r, c));
          if (same) {
            map->z(r, c) = vf * a.z(r, c) + wf * b.z(r, c);
            map->albedo(r, c) = vf * a.albedo(r, c) + wf * b.albedo(r, c);
            map->material(r, c) = a.material(r, c);
            map->material_xy(r, c) = vf * a.material_xy(r, c) + wf * b.material_xy(r, c);
          } else {
            map->z(r, c) = nearer.z(r, c);
            map->albedo(r, c) = nearer.albedo(r, c);
            map->material(r, c) = nearer.material(r, c);
            map->material_xy(r, c) = nearer.material_xy(r, c);
          }
        }
      }
    }
  });
  // Bounds without resampling: each sample is a's, b's or between them, so
  // the depth range and the nearest depths are those of the two maps
  // together. Slopes are not bounded (a sample taken from the other map
  // where materials differ can make a cell steeper than either's), so
  // renderers always look back on these maps.
  cv::Mat nearest, coarse;
  cv::min(cv::Mat(a.tile_min_z), cv::Mat(b.tile_min_z), nearest);
  cv::min(cv::Mat(a.coarse_min_z), cv::Mat(b.coarse_min_z), coarse);
  const cv::Mat1f unbounded(a.slope_bound.size(), std::numeric_limits<float>::infinity());
  for (int k = 0; k < count; ++k) {
    HeightMap* map = maps[k];
    map->z_min = std::min(a.z_min, b.z_min);
    map->z_max = std::max(a.z_max, b.z_max);
    map->tile_min_z = nearest;  // shared, read-only
    map->coarse_min_z = coarse;
    for (int i = 0; i < HeightMap::kRadialBins; ++i) map->radial_min_z[i] = std::min(a.radial_min_z[i], b.radial_min_z[i]);
    map->slope_bound = unbounded;
    map->slope_bound_near = unbounded;
  }
}

bool PlacedHead::Intersect(const cv::Vec3d& o, const cv::Vec3d& d, double s_min, double s_max, double* s_hit,
                           cv::Vec3d* normal_cam, double* albedo) const {
  const cv::Matx33d rt = cam_from_head_rotation.t();
  const cv::Vec3d oh = rt * (o - cam_from_head_translation_mm), dh = rt * d;
  const double len = cv::norm(dh);
  if (len == 0) return false;
  // The slab of head depths the surface occupies, in ray parameter.
  double s0 = s_min, s1 = s_max;
  if (std::abs(dh[2]) > 1e-12) {
    double a = (map->z_min - 1 - oh[2]) / dh[2], b = (map->z_max + 1 - oh[2]) / dh[2];
    if (a > b) std::swap(a, b);
    s0 = std::max(s0, a);
    s1 = std::min(s1, b);
  }
  if (s0 >= s1) return false;
  // f(s) < 0: the ray is in front of the surface (closer to the camera).
  auto f = [&](double s, double* value) {
    const cv::Vec3d p = oh + s * dh;
    double z = 0;
    if (!map->Depth(p[0], p[1], &z)) return false;
    *value = p[2] - z;
    return true;
  };
  const double ds = 0.4 / len;  // 0.4 mm along the ray
  // Start a little past s_min so that a ray leaving the surface (a shadow
  // ray) does not find its own origin.
  double prev_s = std::max(s0, s_min + 0.3 / len), prev_f = 0;
  bool prev_ok = f(prev_s, &prev_f);
  for (double s = prev_s + ds; s <= s1; s += ds) {
    double v = 0;
    const bool ok = f(s, &v);
    // Either sign change is the surface: entering it from the front (a camera
    // ray) or leaving the solid through it (a shadow ray from a wall point
    // behind the head, which the height field's solid reaches).
    if (ok && prev_ok && (prev_f < 0) != (v < 0)) {
      double lo = prev_s, hi = s;
      const bool lo_negative = prev_f < 0;
      for (int k = 0; k < 20; ++k) {
        const double mid = 0.5 * (lo + hi);
        double fm = 0;
        if (!f(mid, &fm)) break;
        ((fm < 0) == lo_negative ? lo : hi) = mid;
      }
      const double sh = 0.5 * (lo + hi);
      const cv::Vec3d p = oh + sh * dh;
      *s_hit = sh;
      *normal_cam = cam_from_head_rotation * map->Normal(p[0], p[1]);
      Material m;
      cv::Vec2d xy;
      map->Surface(p[0], p[1], albedo, &m, &xy);
      return true;
    }
    prev_s = s;
    prev_f = v;
    prev_ok = ok;
  }
  return false;
}

}  // namespace articula::sim
