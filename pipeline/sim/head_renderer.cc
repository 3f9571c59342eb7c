#include "pipeline/sim/head_renderer.h"

#include <cmath>
#include <limits>
#include <random>

#include <opencv2/calib3d.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace articula::sim {

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr int kGaussBits = 20;

inline uint64_t SplitMix(uint64_t& x) {
  uint64_t z = (x += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace

HeadRenderer::HeadRenderer(const Calibration& c, const RenderOptions& options) : calibration_(c), options_(options) {
  const cv::Size size = c.camera_size;
  std::vector<cv::Point2f> raw, norm;
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) raw.emplace_back(static_cast<float>(x), static_cast<float>(y));
  cv::undistortPoints(raw, norm, c.camera_matrix, c.camera_distortion, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-10));
  for (const auto& n : norm) rays_.emplace_back(n.x, n.y, 1.0);
  const cv::Matx33d kinv = c.camera_matrix.inv();
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) pinhole_rays_.push_back(kinv * cv::Vec3d(x, y, 1.0));
  truth_s_ = cv::Mat1f(size, kNaN);
  projector_centre_ = c.ProjectorCentreInCam();
  depth_.create(size);
  clean_.create(size);
  head_s_ = cv::Mat1f(size, kNaN);
  shadow_.create((c.projector_size.height + shadow_scale_ - 1) / shadow_scale_,
                 (c.projector_size.width + shadow_scale_ - 1) / shadow_scale_);
  shadow_s_ = cv::Mat1f(shadow_.size(), kNaN);
  std::mt19937_64 rng(12345);
  std::normal_distribution<float> g(0.0f, 1.0f);
  gauss_.resize(size_t{1} << kGaussBits);
  for (float& v : gauss_) v = g(rng);
}

bool HeadRenderer::HitHead(const PlacedHead& head, const cv::Vec3d& o, const cv::Vec3d& d, double s_guess, double* s_out,
                           cv::Vec3d* normal) const {
  const HeightMap& map = *head.map;
  const double len = cv::norm(d);
  auto f = [&](double s, double* value, double* slope, double* zx, double* zy) {
    const cv::Vec3d p = o + s * d;
    double z = 0;
    if (!map.DepthAndGradient(p[0], p[1], &z, zx, zy)) return false;
    *value = p[2] - z;
    *slope = d[2] - (*zx * d[0] + *zy * d[1]);
    return true;
  };
  // Rays that pass beside the face never meet it: the closest approach of the
  // ray's slab segment to the face's ellipse decides without marching.
  {
    double front = (map.z_min - 1 - o[2]) / d[2], end = (map.z_max + 1 - o[2]) / d[2];
    const double ax = 1.0 / HeadModel::kHalfWidth, ay = 1.0 / HeadModel::kHalfHeight;
    const cv::Vec2d a((o[0] + front * d[0]) * ax, (o[1] + front * d[1]) * ay);
    const cv::Vec2d b((end - front) * d[0] * ax, (end - front) * d[1] * ay);
    const double bb = b.dot(b);
    const double t = bb > 0 ? std::clamp(-a.dot(b) / bb, 0.0, 1.0) : 0.0;
    const cv::Vec2d closest = a + t * b;
    if (closest.dot(closest) > 0.97) return false;  // where HeadModel's surface ends
  }
  double s = s_guess;
  if (!std::isfinite(s)) s = (0.5 * (map.z_min + map.z_max) - o[2]) / d[2];
  double v = 0, dv = 0, zx = 0, zy = 0;
  bool converged = false;
  // Newton on the piecewise-bilinear surface; done when the point is within
  // 5 micrometres of the surface (the slope jumps between cells can make the
  // steps oscillate, so the residual, not the step, decides).
  for (int k = 0; k < 12; ++k) {
    if (!f(s, &v, &dv, &zx, &zy)) break;
    if (std::abs(v) < 0.005) {
      converged = true;
      break;
    }
    if (std::abs(dv) < 1e-6) break;
    s -= v / dv;
  }
  // Newton can land on a surface hidden behind a nearer one (the cheek behind
  // the nose's flank): look back along the ray; if it was already behind the
  // surface, march from the slab's front to the first crossing.
  bool occluded = !converged;
  if (converged)
    for (double back : {1.0, 3.0, 7.0, 15.0, 30.0}) {
      double bv = 0, bdv = 0, bx = 0, by = 0;
      if (f(s - back / len, &bv, &bdv, &bx, &by) && bv >= 0) {
        occluded = true;
        break;
      }
    }
  if (occluded) {
    // Sphere tracing on the height field: while the ray is in front of the
    // surface by f, the surface (slope below kMaxSlope) cannot be reached
    // before the ray has advanced f / (1 + kMaxSlope * lateral) in depth; a
    // step that lands behind the surface is refined by bisection.
    constexpr double kMaxSlope = 8.0;  // the face's limb reaches ~7.3 where it ends
    double front = (map.z_min - 1 - o[2]) / d[2], end = (map.z_max + 1 - o[2]) / d[2];
    if (front > end) std::swap(front, end);
    const double lateral = std::hypot(d[0], d[1]) / std::abs(d[2]);
    const double min_step = 0.2 / len;
    double prev = front, pv = -1, pdv = 0, px = 0, py = 0;
    bool pok = f(prev, &pv, &pdv, &px, &py);
    bool found = false;
    for (int k = 0; k < 400 && prev < end; ++k) {
      // Off the surface's domain nothing can be hit (a crossing needs a valid
      // point in front of the surface first): stride 1 mm there.
      const double advance = !pok ? 5 * min_step
                                  : (pv < 0 ? std::max(min_step, -pv / (1 + kMaxSlope * lateral) / std::abs(d[2])) : min_step);
      const double t = prev + advance;
      double tv = 0, tdv = 0, tx = 0, ty = 0;
      const bool ok = f(t, &tv, &tdv, &tx, &ty);
      if (ok && pok && pv < 0 && tv >= 0) {
        double lo = prev, hi = t;
        for (int j = 0; j < 24; ++j) {
          const double mid = 0.5 * (lo + hi);
          double mv = 0, mdv = 0, mx = 0, my = 0;
          if (!f(mid, &mv, &mdv, &mx, &my)) break;
          (mv < 0 ? lo : hi) = mid;
        }
        s = 0.5 * (lo + hi);
        found = f(s, &v, &dv, &zx, &zy);
        break;
      }
      prev = t;
      pv = tv;
      pok = ok;
    }
    if (!found) return false;
  }
  *s_out = s;
  const cv::Vec3d p = o + s * d;
  *normal = map.Normal(p[0], p[1]);
  return true;
}

void HeadRenderer::RenderShadowMap(const PlacedHead& head) {
  const Calibration& c = calibration_;
  const cv::Matx33d kp_inv = c.projector_matrix.inv();
  const cv::Matx33d cam_from_proj = c.proj_from_cam_rotation.t();
  const cv::Vec3d centre = c.ProjectorCentreInCam();
  const cv::Matx33d rt = head.cam_from_head_rotation.t();
  const cv::Vec3d o_h = rt * (centre - head.cam_from_head_translation_mm);
  tbb::parallel_for(tbb::blocked_range<int>(0, shadow_.rows), [&](const tbb::blocked_range<int>& rows) {
    for (int r = rows.begin(); r != rows.end(); ++r)
      for (int col = 0; col < shadow_.cols; ++col) {
        const cv::Vec3d rp = kp_inv * cv::Vec3d((col + 0.5) * shadow_scale_ - 0.5, (r + 0.5) * shadow_scale_ - 0.5, 1);
        const cv::Vec3d d_h = rt * (cam_from_proj * rp);
        double s = 0;
        cv::Vec3d n;
        if (HitHead(head, o_h, d_h, shadow_s_(r, col), &s, &n)) {
          shadow_(r, col) = static_cast<float>(s);  // rp.z = 1: s is the projector-frame depth
          shadow_s_(r, col) = static_cast<float>(s);
        } else {
          shadow_(r, col) = kInf;
          shadow_s_(r, col) = kNaN;
        }
      }
  });
}

HeadRenderer::PixelSurface HeadRenderer::Trace(const HeadFrameScene& scene, const cv::Vec3d& d, float* s_warm) const {
  const Calibration& c = calibration_;
  const PlacedHead& head = scene.head;
  const cv::Matx33d& rt = head_from_cam_;
  const cv::Vec3d& o_h = camera_in_head_;
  PixelSurface out;
  double s = 0;
  cv::Vec3d n_cam(0, 0, -1), n_h;
  const cv::Vec3d d_h = rt * d;
  if (HitHead(head, o_h, d_h, *s_warm, &s, &n_h)) {
    out.on_head = true;
    *s_warm = static_cast<float>(s);
    n_cam = head.cam_from_head_rotation * n_h;
    const cv::Vec3d p_h = o_h + s * d_h;
    head.map->Surface(p_h[0], p_h[1], &out.albedo, &out.material, &out.material_xy);
  } else {
    *s_warm = kNaN;
    s = scene.wall_z_mm / d[2];
    out.albedo = scene.wall_albedo;
  }
  out.point = s * d;
  const cv::Vec3d q = c.proj_from_cam_rotation * out.point + c.proj_from_cam_translation_mm;
  if (q[2] <= 0) return out;
  const cv::Matx33d& kp = c.projector_matrix;
  out.u = (kp(0, 0) * q[0] + kp(0, 1) * q[1]) / q[2] + kp(0, 2);
  out.v = kp(1, 1) * q[1] / q[2] + kp(1, 2);
  if (out.u < -0.5 || out.v < -0.5 || out.u > c.projector_size.width - 0.5 || out.v > c.projector_size.height - 0.5)
    return out;
  const int sc = std::clamp(static_cast<int>((out.u + 0.5) / shadow_scale_), 0, shadow_.cols - 1);
  const int sr = std::clamp(static_cast<int>((out.v + 0.5) / shadow_scale_), 0, shadow_.rows - 1);
  // Lit unless the head is nearer the projector along this ray (the head
  // never shadows itself within 2 mm of its own depth: the shadow map's
  // coarser sampling).
  const bool shadowed = out.on_head ? q[2] > shadow_(sr, sc) + 2.0 : std::isfinite(shadow_(sr, sc));
  out.cos_incidence = n_cam.dot(cv::normalize(projector_centre_ - out.point));
  out.lit = !shadowed && out.cos_incidence > 0;
  return out;
}

void HeadRenderer::BeginFrame(const HeadFrameScene& scene) {
  head_from_cam_ = scene.head.cam_from_head_rotation.t();
  camera_in_head_ = head_from_cam_ * (-scene.head.cam_from_head_translation_mm);
  RenderShadowMap(scene.head);
}

void HeadRenderer::Render(const HeadFrameScene& scene, const cv::Mat1b& pattern, uint64_t seed, cv::Mat1b* image) {
  const cv::Size size = calibration_.camera_size;
  BeginFrame(scene);
  image->create(size);
  const RenderOptions& o = options_;
  const uint64_t mask = (uint64_t{1} << kGaussBits) - 1;
  tbb::parallel_for(tbb::blocked_range<int>(0, size.height), [&](const tbb::blocked_range<int>& rows) {
    for (int y = rows.begin(); y != rows.end(); ++y) {
      uint64_t state = seed * 0x2545F4914F6CDD1Dull + static_cast<uint64_t>(y) * 0x9E3779B97F4A7C15ull;
      for (int x = 0; x < size.width; ++x) {
        const PixelSurface p = Trace(scene, rays_[static_cast<size_t>(y) * size.width + x], &head_s_(y, x));
        depth_(y, x) = static_cast<float>(p.point[2]);
        double value = p.albedo * o.ambient;
        if (p.lit) value += p.albedo * o.projector_gain * p.cos_incidence * SamplePattern(pattern, p.u, p.v) / 255.0;
        if (o.gamma != 1.0) value = 255.0 * std::pow(std::max(value, 0.0) / 255.0, 1.0 / o.gamma);
        clean_(y, x) = static_cast<float>(value);
        const double noisy = value + std::sqrt(PixelVariance(o, value)) * gauss_[SplitMix(state) & mask];
        (*image)(y, x) = cv::saturate_cast<uint8_t>(std::lround(noisy));
      }
    }
  });
}

void HeadRenderer::RenderTruth(const HeadFrameScene& scene, HeadTruth* truth) {
  const cv::Size size = calibration_.camera_size;
  BeginFrame(scene);
  GroundTruth& gt = truth->truth;
  gt.points_mm.create(size);
  gt.lit.create(size);
  gt.primitive.create(size);
  truth->material.create(size);
  truth->surface_xy.create(size);
  truth->albedo.create(size);
  tbb::parallel_for(tbb::blocked_range<int>(0, size.height), [&](const tbb::blocked_range<int>& rows) {
    for (int y = rows.begin(); y != rows.end(); ++y)
      for (int x = 0; x < size.width; ++x) {
        const PixelSurface p = Trace(scene, pinhole_rays_[static_cast<size_t>(y) * size.width + x], &truth_s_(y, x));
        gt.points_mm(y, x) = cv::Vec3f(p.point);
        gt.lit(y, x) = p.lit ? 255 : 0;
        gt.primitive(y, x) = p.on_head ? 1 : 0;
        truth->material(y, x) = static_cast<uint8_t>(p.material);
        truth->albedo(y, x) = static_cast<float>(p.albedo);
        const bool skin = p.material == Material::kSkin || p.material == Material::kLip || p.material == Material::kMarker;
        truth->surface_xy(y, x) = skin ? cv::Vec2f(p.material_xy) : cv::Vec2f(kNaN, kNaN);
      }
  });
  MarkEdges(&gt);
}

}  // namespace articula::sim
