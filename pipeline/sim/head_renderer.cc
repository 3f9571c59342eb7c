#include "pipeline/sim/head_renderer.h"

#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include <opencv2/calib3d.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace articula::sim {

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();
// 2^16 standard normal values (256 KB, cache-resident), indexed by a
// per-pixel hash: a 1/65536 quantisation of the distribution.
constexpr int kGaussBits = 16;

inline bool IsSkin(Material m) { return m == Material::kSkin || m == Material::kLip || m == Material::kMarker; }

inline uint64_t SplitMix(uint64_t& x) {
  uint64_t z = (x += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// The noise of one image row: each row's state is hashed from the frame's
// seed and the row (streams that were offsets of each other would make pixel
// (x, y) reuse the draw of (x + 1, y - 1): diagonal stripes), and each
// pixel's draw is hashed from its column and the row's state.
inline uint32_t RowState(uint64_t seed, int y) {
  uint64_t s = seed ^ (static_cast<uint64_t>(y) * 0xD1B54A32D192ED03ull);
  return static_cast<uint32_t>(SplitMix(s) >> 32);
}

// The Gaussian table index of pixel x in a row: murmur3's finalizer of
// x * golden + row state (a bijection of x within the row), top bits.
inline uint32_t NoiseIndex(uint32_t row, int x) {
  uint32_t h = static_cast<uint32_t>(x) * 0x9E3779B1u + row;
  h ^= h >> 16;
  h *= 0x85EBCA6Bu;
  h ^= h >> 13;
  h *= 0xC2B2AE35u;
  h ^= h >> 16;
  return h >> (32 - kGaussBits);
}

// One row of in-between light, albedo * (ambient + gain * P(u)), from two
// instants' (albedo, gain, u, v) per pixel, for a pattern whose rows are
// alike (`row`: its values, the last repeated once). A plain function of
// restrict pointers, so that GCC vectorises it (with AVX2 gathers for the
// pattern where the build allows them: ARTICULA_GATHER_FLAGS).
void InterpolateRow(const float* __restrict__ pa, const float* __restrict__ pb, const float* __restrict__ row, float vf,
                    float wf, float ambient, float last, int width, float* __restrict__ out) {
  for (int x = 0; x < width; ++x) {
    const float albedo = vf * pa[4 * x] + wf * pb[4 * x], gain = vf * pa[4 * x + 1] + wf * pb[4 * x + 1];
    float u = vf * pa[4 * x + 2] + wf * pb[4 * x + 2];
    u = u < 0.0f ? 0.0f : (u > last ? last : u);
    const int x0 = static_cast<int>(u);
    const float f = u - static_cast<float>(x0);
    const float p = row[x0] + f * (row[x0 + 1] - row[x0]);
    out[x] = albedo * (ambient + gain * p);
  }
}

}  // namespace

HeadRenderer::HeadRenderer(const Calibration& c, const RenderOptions& options) : calibration_(c), options_(options) {
  const cv::Size size = c.camera_size;
  std::vector<cv::Point2f> raw, norm;
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) raw.emplace_back(static_cast<float>(x), static_cast<float>(y));
  cv::undistortPoints(raw, norm, c.camera_matrix, c.camera_distortion, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-10));
  for (const auto& n : norm) {
    rays_.emplace_back(n.x, n.y, 1.0);
    ray_x_.push_back(n.x);
    ray_y_.push_back(n.y);
  }
  const cv::Matx33d kinv = c.camera_matrix.inv();
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) pinhole_rays_.push_back(kinv * cv::Vec3d(x, y, 1.0));
  truth_s_ = cv::Mat1f(size, kNaN);
  projector_centre_ = c.ProjectorCentreInCam();
  pinhole_ = std::all_of(c.camera_distortion.begin(), c.camera_distortion.end(), [](double k) { return k == 0; });
  read_var_ = static_cast<float>(options.read_noise * options.read_noise);
  shot_ = static_cast<float>(options.shot_noise);
  depth_.create(size);
  clean_.create(size);
  head_s_ = cv::Mat1f(size, kNaN);
  shadow_.create((c.projector_size.height + shadow_scale_ - 1) / shadow_scale_,
                 (c.projector_size.width + shadow_scale_ - 1) / shadow_scale_);
  shadow_s_ = cv::Mat1f(shadow_.size(), kNaN);
  shadow_s_prev_ = cv::Mat1f(shadow_.size(), kNaN);
  std::mt19937_64 rng(12345);
  std::normal_distribution<float> g(0.0f, 1.0f);
  gauss_.resize(size_t{1} << kGaussBits);
  for (float& v : gauss_) v = g(rng);
}

bool HeadRenderer::HitHead(const PlacedHead& head, const cv::Vec3d& o, const cv::Vec3d& d, double s_guess, double* s_out,
                           cv::Vec3d* normal) const {
  const HeightMap& map = *head.map;
  auto f = [&](double s, double* value, double* slope, double* zx, double* zy) {
    const cv::Vec3d p = o + s * d;
    double z = 0;
    if (!map.DepthAndGradient(p[0], p[1], &z, zx, zy)) return false;
    *value = p[2] - z;
    *slope = d[2] - (*zx * d[0] + *zy * d[1]);
    return true;
  };
  // Rays that pass beside the face never meet it: the closest approach of the
  // ray's slab segment to the face's ellipse decides without marching. A ray
  // that met the head last time skips the test (Newton, or the march if
  // Newton fails, decides).
  const double inv_dz = 1.0 / d[2];
  double front = (map.z_min - 1 - o[2]) * inv_dz, end = (map.z_max + 1 - o[2]) * inv_dz;
  if (front > end) std::swap(front, end);
  if (!std::isfinite(s_guess)) {
    const double ax = 1.0 / HeadModel::kHalfWidth, ay = 1.0 / HeadModel::kHalfHeight;
    const cv::Vec2d a((o[0] + front * d[0]) * ax, (o[1] + front * d[1]) * ay);
    const cv::Vec2d b((end - front) * d[0] * ax, (end - front) * d[1] * ay);
    const double aa = a.dot(a), ab = a.dot(b), bb = b.dot(b);
    const double t = bb > 0 ? std::clamp(-ab / bb, 0.0, 1.0) : 0.0;
    const cv::Vec2d closest = a + t * b;
    // Where HeadModel's neutral surface ends. (A jaw opened wide carries the
    // chin's bottom edge up to 3.5 mm past it, to the map's border; that band
    // is not drawn, in the frames and the ground truth alike.)
    constexpr double kOutline = 0.97;
    const double rho_closest = closest.dot(closest);
    if (rho_closest > kOutline) return false;
    // Towards its outline the face recedes (HeightMap::radial_min_z): split
    // the segment into pieces; a piece whose deepest point is still in front
    // of the nearest surface at the piece's smallest radius meets nothing.
    // (The whole segment, not only its part within the outline: an open
    // jaw's chin band lies beyond it.) Rays passing beside the face end here.
    if (d[2] > 0) {
      constexpr int kPieces = 12;
      constexpr double piece = 1.0 / kPieces;
      const auto rho = [&](double u) { return aa + u * (2 * ab + u * bb); };
      int first = kPieces;
      for (int k = 0; k < kPieces && first == kPieces; ++k) {
        const double u0 = k * piece, u1 = u0 + piece;
        const double rho_min = (t >= u0 && t <= u1) ? rho_closest : std::min(rho(u0), rho(u1));
        const double z_deepest = o[2] + (front + u1 * (end - front)) * d[2];
        if (z_deepest >= map.RadialMinZ(rho_min)) first = k;
      }
      if (first == kPieces) return false;
      front += first * piece * (end - front);
    }
  }
  // Skip to the first tile crossing where the ray reaches the nearest
  // surface depth within a tile of it (HeightMap::tile_min_z, and
  // coarse_min_z for long strides): each step moves the ray under one tile
  // sideways, so the surface it could meet during the step is within a
  // tile of where the step starts. A ray that never gets there misses
  // (most misses end here, not in the march). Done at most once per ray,
  // when needed: for a ray without a warm start, or Newton failing.
  const double side = std::max({std::abs(d[0]), std::abs(d[1]), 1e-9});
  const double ds_fine = std::min(map.step_mm * HeightMap::kDepthTile / side, (end - front) / 4);
  const double ds_coarse = std::min(map.step_mm * HeightMap::kCoarseDepthTile / side, (end - front) / 4);
  // How far from t the ray provably meets no surface (0: not proven).
  const auto clear_step = [&](double t) {
    const cv::Vec3d p = o + t * d;
    if (o[2] + std::min(t + ds_coarse, end) * d[2] < map.CoarseMinZ(p[0], p[1])) return ds_coarse;
    if (o[2] + std::min(t + ds_fine, end) * d[2] < map.TileMinZ(p[0], p[1])) return ds_fine;
    return 0.0;
  };
  double reachable = 0;
  bool reachable_known = false;
  const auto first_reachable = [&]() {
    if (!reachable_known) {
      double t = front;
      for (double step = 0; t < end && (step = clear_step(t)) > 0;) t += step;
      reachable = t;
      reachable_known = true;
    }
    return reachable;
  };
  // A ray without a warm start begins at its first reachable tile, or misses.
  double s = s_guess;
  if (!std::isfinite(s)) {
    s = first_reachable();
    if (s >= end) return false;
  }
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
  // surface, march from the slab's front to the first crossing. No look back
  // is needed where the surface around the hit is too flat to reach the ray:
  // 30 mm back along the ray lies within lateral * 30 mm (< kSlopeReachMm)
  // of the hit, where the surface stays above z_hit - K * lateral * depth,
  // behind the ray while K * lateral < 1 (K the map's slope bound there).
  const double lateral2 = (d[0] * d[0] + d[1] * d[1]) * inv_dz * inv_dz;
  bool occluded = !converged;
  bool provably_clear = false;
  if (converged && lateral2 * 900 < HeightMap::kSlopeReachMm * HeightMap::kSlopeReachMm) {
    const cv::Vec3d p_hit = o + s * d;
    const double reach = lateral2 * 900 <= HeightMap::kSlopeReachNearMm * HeightMap::kSlopeReachNearMm
                             ? HeightMap::kSlopeReachNearMm
                             : HeightMap::kSlopeReachMm;
    const double k = map.SlopeBound(p_hit[0], p_hit[1], reach);
    provably_clear = k * k * lateral2 < 0.81;
  }
  const double lateral = provably_clear ? 0.0 : std::sqrt(lateral2);
  const double len = provably_clear ? 1.0 : std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  if (converged && !provably_clear)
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
    {
      const double t = first_reachable();
      if (t >= end) return false;
      front = t;
    }
    const double min_step = 0.2 / len;
    double prev = front, pv = -1, pdv = 0, px = 0, py = 0;
    bool pok = f(prev, &pv, &pdv, &px, &py);
    bool found = false;
    for (int k = 0; k < 400 && prev < end; ++k) {
      // Off the surface's domain nothing can be hit (a crossing needs a valid
      // point in front of the surface first): stride 1 mm there.
      double advance = !pok ? 5 * min_step
                            : (pv < 0 ? std::max(min_step, -pv / (1 + kMaxSlope * lateral) / std::abs(d[2])) : min_step);
      // A whole tile step where the tiles prove it clear (past the face's
      // receding edge, off the map): the ray then ends in front of any
      // surface there, so the crossing test below stays valid.
      if (advance < ds_coarse) advance = std::max(advance, clear_step(prev));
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
  // The last evaluation was at s: its gradient is the bilinear surface's.
  *normal = cv::normalize(cv::Vec3d(zx, zy, -1.0));
  return true;
}

void HeadRenderer::RenderShadowMap(const PlacedHead& head) {
  const Calibration& c = calibration_;
  const cv::Matx33d kp_inv = c.projector_matrix.inv();
  const cv::Matx33d cam_from_proj = c.proj_from_cam_rotation.t();
  const cv::Vec3d centre = c.ProjectorCentreInCam();
  const cv::Matx33d rt = head.cam_from_head_rotation.t();
  const cv::Vec3d o_h = rt * (centre - head.cam_from_head_translation_mm);
  // Texels whose ray passes outside the head's box in the projector image
  // see no head (the projector has no distortion in this model).
  const HeightMap& m = *head.map;
  double u_lo = 1e9, u_hi = -1e9, v_lo = 1e9, v_hi = -1e9;
  bool box_ok = true;
  for (double hx : {m.x0, m.x0 + m.step_mm * (m.z.cols - 1)})
    for (double hy : {m.y0, m.y0 + m.step_mm * (m.z.rows - 1)})
      for (double hz : {static_cast<double>(m.z_min), static_cast<double>(m.z_max)}) {
        const cv::Vec3d q = c.proj_from_cam_rotation * (head.cam_from_head_rotation * cv::Vec3d(hx, hy, hz) +
                                                        head.cam_from_head_translation_mm) +
                            c.proj_from_cam_translation_mm;
        if (q[2] <= 0) box_ok = false;
        const double u = (c.projector_matrix(0, 0) * q[0] + c.projector_matrix(0, 1) * q[1]) / q[2] + c.projector_matrix(0, 2);
        const double v = c.projector_matrix(1, 1) * q[1] / q[2] + c.projector_matrix(1, 2);
        u_lo = std::min(u_lo, u);
        u_hi = std::max(u_hi, u);
        v_lo = std::min(v_lo, v);
        v_hi = std::max(v_hi, v);
      }
  RowKernelFrame frame;
  FillMapFrame(m, &frame);
  const cv::Matx33d to_head = rt * cam_from_proj * kp_inv;  // projector pixel (u, v, 1) to a head-frame direction
  const float origin[3] = {static_cast<float>(o_h[0]), static_cast<float>(o_h[1]), static_cast<float>(o_h[2])};
  tbb::parallel_for(tbb::blocked_range<int>(0, shadow_.rows), [&](const tbb::blocked_range<int>& rows) {
    std::vector<float> warm(static_cast<size_t>(shadow_.cols)), hit(static_cast<size_t>(shadow_.cols));
    std::vector<uint8_t> settled(static_cast<size_t>(shadow_.cols));
    for (int r = rows.begin(); r != rows.end(); ++r) {
      // The texels whose rays can meet the head's box: one span of the row.
      const double tv = (r + 0.5) * shadow_scale_ - 0.5;
      int c0 = 0, c1 = shadow_.cols;
      if (box_ok) {
        if (tv < v_lo - 1 || tv > v_hi + 1) c1 = 0;
        while (c0 < c1 && (c0 + 0.5) * shadow_scale_ - 0.5 < u_lo - 1) ++c0;
        while (c1 > c0 && (c1 - 0.5) * shadow_scale_ - 0.5 > u_hi + 1) --c1;
      }
      float* sh = shadow_.ptr<float>(r);
      float* s1 = shadow_s_.ptr<float>(r);
      float* s0 = shadow_s_prev_.ptr<float>(r);
      for (int col = 0; col < shadow_.cols; ++col)
        if (col < c0 || col >= c1) {
          sh[col] = kInf;
          s1[col] = s0[col] = kNaN;
        }
      if (c0 >= c1) continue;
      const int n = c1 - c0;
      for (int i = 0; i < n; ++i) {
        const int col = c0 + i;
        warm[i] = std::isnan(s0[col]) ? s1[col] : 2 * s1[col] - s0[col];  // extrapolated, as for camera rays
        s0[col] = s1[col];
      }
      const cv::Vec3d a = to_head * cv::Vec3d((c0 + 0.5) * shadow_scale_ - 0.5, tv, 1);
      const cv::Vec3d step = to_head * cv::Vec3d(shadow_scale_, 0, 0);
      const float d0[3] = {static_cast<float>(a[0]), static_cast<float>(a[1]), static_cast<float>(a[2])};
      const float d_step[3] = {static_cast<float>(step[0]), static_cast<float>(step[1]), static_cast<float>(step[2])};
      TraceShadowRowWarm(frame, origin, d0, d_step, warm.data(), n, hit.data(), settled.data());
      for (int i = 0; i < n; ++i) {
        const int col = c0 + i;
        if (settled[i]) {
          sh[col] = s1[col] = hit[i];  // rp.z = 1: s is the projector-frame depth
          continue;
        }
        const cv::Vec3d d_h = to_head * cv::Vec3d((col + 0.5) * shadow_scale_ - 0.5, tv, 1);
        double s = 0;
        cv::Vec3d normal;
        if (HitHead(head, o_h, d_h, warm[i], &s, &normal)) {
          sh[col] = s1[col] = static_cast<float>(s);
        } else {
          sh[col] = kInf;
          s1[col] = kNaN;
        }
      }
    }
  });
}

HeadRenderer::PixelSurface HeadRenderer::Trace(const HeadFrameScene& scene, const Placement& placement,
                                               const cv::Mat1f& shadow, const cv::Vec3d& d,
                                               float* s_warm, bool stop_on_wall) const {
  const Calibration& c = calibration_;
  const PlacedHead& head = scene.head;
  const cv::Matx33d& rt = placement.head_from_cam;
  const cv::Vec3d& o_h = placement.camera_in_head;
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
    if (stop_on_wall) return out;  // the caller has the wall's geometry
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
  const int sc = std::clamp(static_cast<int>((out.u + 0.5) / shadow_scale_), 0, shadow.cols - 1);
  const int sr = std::clamp(static_cast<int>((out.v + 0.5) / shadow_scale_), 0, shadow.rows - 1);
  // Lit unless the head is nearer the projector along this ray (the head
  // never shadows itself within 2 mm of its own depth: the shadow map's
  // coarser sampling).
  const bool shadowed = out.on_head ? q[2] > shadow(sr, sc) + 2.0 : std::isfinite(shadow(sr, sc));
  out.cos_incidence = n_cam.dot(cv::normalize(projector_centre_ - out.point));
  out.lit = !shadowed && out.cos_incidence > 0;
  return out;
}

HeadRenderer::Placement HeadRenderer::Place(const HeadFrameScene& scene) {
  Placement p;
  p.head_from_cam = scene.head.cam_from_head_rotation.t();
  p.camera_in_head = p.head_from_cam * (-scene.head.cam_from_head_translation_mm);
  return p;
}

void HeadRenderer::BeginFrame(const HeadFrameScene& scene) {
  placement_ = Place(scene);
  RenderShadowMap(scene.head);
}

void HeadRenderer::Expose(const float* __restrict__ value, uint32_t row_state, int width,
                          uint8_t* __restrict__ out) const {
  const RenderOptions& o = options_;
  const float* __restrict__ gauss = gauss_.data();
  const float read_var = read_var_, shot = shot_;
  if (o.gamma != 1.0) {
    for (int x = 0; x < width; ++x) {
      const float v = static_cast<float>(255.0 * std::pow(std::max(value[x], 0.0f) / 255.0, 1.0 / o.gamma));
      const float noisy = v + std::sqrt(read_var + shot * v) * gauss[NoiseIndex(row_state, x)];
      out[x] = static_cast<uint8_t>(std::clamp(noisy + 0.5f, 0.0f, 255.0f));
    }
    return;
  }
  // PixelVariance in float; rounding to nearest, clipped to 8 bits. Written
  // branch-free so that it vectorises (AVX2 gathers the table).
  for (int x = 0; x < width; ++x) {
    const float v = value[x] > 0.0f ? value[x] : 0.0f;
    float noisy = v + std::sqrt(read_var + shot * v) * gauss[NoiseIndex(row_state, x)] + 0.5f;
    noisy = noisy < 0.0f ? 0.0f : noisy;
    noisy = noisy > 255.0f ? 255.0f : noisy;
    out[x] = static_cast<uint8_t>(static_cast<int>(noisy));
  }
}

void HeadRenderer::Render(const HeadFrameScene& scene, const cv::Mat1b& pattern, uint64_t seed, cv::Mat1b* image) {
  const cv::Size size = calibration_.camera_size;
  BeginFrame(scene);
  image->create(size);
  const RenderOptions& o = options_;
  tbb::parallel_for(tbb::blocked_range<int>(0, size.height), [&](const tbb::blocked_range<int>& rows) {
    for (int y = rows.begin(); y != rows.end(); ++y) {
      float* clean = clean_.ptr<float>(y);
      for (int x = 0; x < size.width; ++x) {
        const PixelSurface p = Trace(scene, placement_, shadow_, rays_[static_cast<size_t>(y) * size.width + x], &head_s_(y, x));
        depth_(y, x) = static_cast<float>(p.point[2]);
        double value = p.albedo * o.ambient;
        if (p.lit) value += p.albedo * o.projector_gain * p.cos_incidence * SamplePattern(pattern, p.u, p.v) / 255.0;
        clean[x] = static_cast<float>(value);
      }
      Expose(clean, RowState(seed, y), size.width, image->ptr<uint8_t>(y));
    }
  });
}

void HeadRenderer::TraceGeometry(const HeadFrameScene& scene, FrameGeometry* g) {
  const cv::Size size = calibration_.camera_size;
  BeginFrame(scene);
  const RenderOptions& o = options_;
  g->shade.create(size);
  g->depth.create(size);
  g->kind.create(size);
  g->surface_xy.create(size);
  shadow_.copyTo(g->shadow);
  if (key_s_prev_.size() != size) key_s_prev_ = cv::Mat1f(size, kNaN);
  // The wall as seen through each pixel does not change; only its shadows do.
  if (wall_z_cached_ != scene.wall_z_mm || wall_.size() != rays_.size()) {
    wall_.resize(rays_.size());
    for (size_t i = 0; i < rays_.size(); ++i) {
      const cv::Vec3d p = scene.wall_z_mm / rays_[i][2] * rays_[i];
      const cv::Vec3d q = calibration_.proj_from_cam_rotation * p + calibration_.proj_from_cam_translation_mm;
      WallPixel& wp = wall_[i];
      wp.depth = static_cast<float>(p[2]);
      wp.shadow_index = -1;
      if (q[2] <= 0) continue;
      const cv::Matx33d& kp = calibration_.projector_matrix;
      const double u = (kp(0, 0) * q[0] + kp(0, 1) * q[1]) / q[2] + kp(0, 2), v = kp(1, 1) * q[1] / q[2] + kp(1, 2);
      if (u < -0.5 || v < -0.5 || u > calibration_.projector_size.width - 0.5 || v > calibration_.projector_size.height - 0.5)
        continue;
      const double cos_in = cv::Vec3d(0, 0, -1).dot(cv::normalize(projector_centre_ - p));
      if (cos_in <= 0) continue;
      wp.u = static_cast<float>(u);
      wp.v = static_cast<float>(v);
      wp.gain = static_cast<float>(o.projector_gain * cos_in / 255.0);
      const int sc = std::clamp(static_cast<int>((u + 0.5) / shadow_scale_), 0, shadow_.cols - 1);
      const int sr = std::clamp(static_cast<int>((v + 0.5) / shadow_scale_), 0, shadow_.rows - 1);
      wp.shadow_index = sr * shadow_.cols + sc;
    }
    wall_z_cached_ = scene.wall_z_mm;
  }
  // Pixels outside the head's image bounding box see the wall (through a
  // lens without distortion, where the box's projection bounds the head).
  cv::Rect box(0, 0, size.width, size.height);
  if (pinhole_) {
    const HeightMap& m = *scene.head.map;
    double x_lo = 1e9, x_hi = -1e9, y_lo = 1e9, y_hi = -1e9;
    for (double hx : {m.x0, m.x0 + m.step_mm * (m.z.cols - 1)})
      for (double hy : {m.y0, m.y0 + m.step_mm * (m.z.rows - 1)})
        for (double hz : {static_cast<double>(m.z_min), static_cast<double>(m.z_max)}) {
          const cv::Vec3d c = scene.head.cam_from_head_rotation * cv::Vec3d(hx, hy, hz) + scene.head.cam_from_head_translation_mm;
          const cv::Matx33d& k = calibration_.camera_matrix;
          const double u = k(0, 0) * c[0] / c[2] + k(0, 2), v = k(1, 1) * c[1] / c[2] + k(1, 2);
          x_lo = std::min(x_lo, u);
          x_hi = std::max(x_hi, u);
          y_lo = std::min(y_lo, v);
          y_hi = std::max(y_hi, v);
        }
    box = cv::Rect(cv::Point(static_cast<int>(std::floor(x_lo)) - 2, static_cast<int>(std::floor(y_lo)) - 2),
                   cv::Point(static_cast<int>(std::ceil(x_hi)) + 3, static_cast<int>(std::ceil(y_hi)) + 3)) &
          cv::Rect(0, 0, size.width, size.height);
  }
  const float* shadow = shadow_.ptr<float>(0);
  const float wall_albedo = static_cast<float>(scene.wall_albedo);
  const auto wall_pixel = [&](int y, int x) {
    const WallPixel& wp = wall_[static_cast<size_t>(y) * size.width + x];
    const bool lit = wp.shadow_index >= 0 && !std::isfinite(shadow[wp.shadow_index]);
    g->shade.ptr<cv::Vec4f>(y)[x] = cv::Vec4f(wall_albedo, lit ? wp.gain : 0.0f, wp.u, wp.v);
    g->depth.ptr<float>(y)[x] = wp.depth;
    g->kind.ptr<uint8_t>(y)[x] = lit ? 16 : 0;
    g->surface_xy.ptr<cv::Vec2f>(y)[x] = cv::Vec2f(kNaN, kNaN);
  };
  // Pixels [x0, x1) of row y see the wall, no head (no warm start).
  const auto wall_span = [&](int y, int x0, int x1) {
    float* s1 = head_s_.ptr<float>(y);
    float* s0 = key_s_prev_.ptr<float>(y);
    for (int x = x0; x < x1; ++x) {
      s1[x] = s0[x] = kNaN;
      wall_pixel(y, x);
    }
  };
  const RowKernelFrame kernel = KernelFrame(scene);
  const HeightMap& map = *scene.head.map;
  std::atomic<int64_t> settled_total{0};
  tbb::parallel_for(tbb::blocked_range<int>(0, size.height), [&](const tbb::blocked_range<int>& rows) {
    int64_t settled_here = 0;
    const int n = box.width;
    std::vector<float> warm(n), s(n), albedo(n), gain(n), u(n), v(n);
    std::vector<int32_t> sample(n);
    std::vector<uint8_t> lit(n), settled(n);
    const RowKernelOut out{s.data(), albedo.data(), gain.data(), u.data(), v.data(), sample.data(), lit.data(), settled.data()};
    for (int y = rows.begin(); y != rows.end(); ++y) {
      if (n <= 0 || y < box.y || y >= box.y + box.height) {
        wall_span(y, 0, size.width);
        continue;
      }
      wall_span(y, 0, box.x);
      wall_span(y, box.x + n, size.width);
      // Warm starts extrapolated from the last two calls (smooth motion):
      // Newton then mostly stops at its first evaluation.
      float* s1 = head_s_.ptr<float>(y) + box.x;
      float* s0 = key_s_prev_.ptr<float>(y) + box.x;
      for (int i = 0; i < n; ++i) {
        warm[i] = std::isnan(s0[i]) ? s1[i] : 2 * s1[i] - s0[i];
        s0[i] = s1[i];
      }
      const size_t first = static_cast<size_t>(y) * size.width + box.x;
      TraceRowWarm(kernel, &ray_x_[first], &ray_y_[first], warm.data(), n, out);
      cv::Vec4f* shade = g->shade.ptr<cv::Vec4f>(y) + box.x;
      float* depth = g->depth.ptr<float>(y) + box.x;
      uint8_t* kind = g->kind.ptr<uint8_t>(y) + box.x;
      cv::Vec2f* surface = g->surface_xy.ptr<cv::Vec2f>(y) + box.x;
      const uint8_t* materials = map.material.ptr<uint8_t>(0);
      const cv::Vec2f* material_xy = map.material_xy.ptr<cv::Vec2f>(0);
      for (int i = 0; i < n; ++i) {
        const int x = box.x + i;
        if (settled[i]) {
          ++settled_here;
          const Material material = static_cast<Material>(materials[sample[i]]);
          s1[i] = s[i];
          shade[i] = cv::Vec4f(albedo[i], gain[i], u[i], v[i]);
          depth[i] = s[i];
          kind[i] = static_cast<uint8_t>(static_cast<int>(material) + (lit[i] ? 16 : 0));
          surface[i] = IsSkin(material) ? material_xy[sample[i]] : cv::Vec2f(kNaN, kNaN);
          continue;
        }
        // The exact path: cold rays, Newton unsettled, a possible occluder.
        float w = warm[i];
        PixelSurface p = Trace(scene, placement_, shadow_, rays_[first + i], &w, true);
        s1[i] = w;
        if (!p.on_head) {
          wall_pixel(y, x);
          continue;
        }
        shade[i] = cv::Vec4f(static_cast<float>(p.albedo),
                             p.lit ? static_cast<float>(o.projector_gain * p.cos_incidence / 255.0) : 0.0f,
                             static_cast<float>(p.u), static_cast<float>(p.v));
        depth[i] = static_cast<float>(p.point[2]);
        kind[i] = static_cast<uint8_t>(static_cast<int>(p.material) + (p.lit ? 16 : 0));
        surface[i] = IsSkin(p.material) ? cv::Vec2f(p.material_xy) : cv::Vec2f(kNaN, kNaN);
      }
    }
    settled_total += settled_here;
  });
  settled_ = settled_total;
}

void HeadRenderer::FillMapFrame(const HeightMap& map, RowKernelFrame* out) {
  RowKernelFrame& f = *out;
  CV_Assert(map.z.isContinuous() && map.albedo.isContinuous() && map.material.isContinuous() &&
            map.material_xy.isContinuous());
  f.z = map.z.ptr<float>(0);
  f.albedo = map.albedo.ptr<float>(0);
  f.cols = map.z.cols;
  f.rows = map.z.rows;
  f.stride = map.z.cols;
  f.x0 = static_cast<float>(map.x0);
  f.y0 = static_cast<float>(map.y0);
  f.inv_step = static_cast<float>(map.inv_step_mm);
  f.slope_far = map.slope_bound.ptr<float>(0);
  f.slope_near = map.slope_bound_near.ptr<float>(0);
  f.tile_cols = map.slope_bound.cols;
  f.tile_rows = map.slope_bound.rows;
  f.tile_stride = static_cast<int>(map.slope_bound.step1());
  CV_Assert(map.slope_bound_near.size() == map.slope_bound.size() &&
            map.slope_bound_near.step1() == map.slope_bound.step1());
  f.inv_tile = 1.0f / HeightMap::kSlopeTile;
  f.reach_far2 = static_cast<float>(HeightMap::kSlopeReachMm * HeightMap::kSlopeReachMm);
  f.reach_near2 = static_cast<float>(HeightMap::kSlopeReachNearMm * HeightMap::kSlopeReachNearMm);
}

RowKernelFrame HeadRenderer::KernelFrame(const HeadFrameScene& scene) const {
  const Calibration& c = calibration_;
  const HeightMap& map = *scene.head.map;
  RowKernelFrame f;
  for (int i = 0; i < 9; ++i) {
    f.head_from_cam[i] = static_cast<float>(placement_.head_from_cam.val[i]);
    f.cam_from_head[i] = static_cast<float>(scene.head.cam_from_head_rotation.val[i]);
    f.proj_from_cam[i] = static_cast<float>(c.proj_from_cam_rotation.val[i]);
  }
  for (int i = 0; i < 3; ++i) {
    f.camera_in_head[i] = static_cast<float>(placement_.camera_in_head[i]);
    f.proj_translation[i] = static_cast<float>(c.proj_from_cam_translation_mm[i]);
    f.projector_centre[i] = static_cast<float>(projector_centre_[i]);
  }
  FillMapFrame(map, &f);
  const cv::Matx33d& kp = c.projector_matrix;
  f.k00 = static_cast<float>(kp(0, 0));
  f.k01 = static_cast<float>(kp(0, 1));
  f.k02 = static_cast<float>(kp(0, 2));
  f.k11 = static_cast<float>(kp(1, 1));
  f.k12 = static_cast<float>(kp(1, 2));
  f.proj_width = static_cast<float>(c.projector_size.width);
  f.proj_height = static_cast<float>(c.projector_size.height);
  f.shadow = shadow_.ptr<float>(0);
  f.shadow_cols = shadow_.cols;
  f.shadow_rows = shadow_.rows;
  f.shadow_stride = static_cast<int>(shadow_.step1());
  f.inv_shadow_scale = 1.0f / static_cast<float>(shadow_scale_);
  f.gain = static_cast<float>(options_.projector_gain / 255.0);
  return f;
}

PreparedPattern::PreparedPattern(const cv::Mat1b& pattern) : image(pattern) {
  columns_only = !pattern.empty();
  for (int r = 1; r < pattern.rows && columns_only; ++r)
    columns_only = std::memcmp(pattern.ptr(r), pattern.ptr(0), pattern.cols) == 0;
  if (!columns_only) return;
  row.resize(static_cast<size_t>(pattern.cols) + 1);
  for (int c = 0; c < pattern.cols; ++c) row[c] = pattern(0, c);
  row[pattern.cols] = row[pattern.cols - 1];
}

void HeadRenderer::RenderBetween(const FrameGeometry& a, const FrameGeometry& b, double w, const HeadFrameScene& scene,
                                 const PreparedPattern& pattern, uint64_t seed, cv::Mat1b* image) {
  BetweenFrame frame;
  frame.w = w;
  frame.scene = &scene;
  frame.pattern = &pattern;
  frame.seed = seed;
  frame.image = image;
  RenderBetween(a, b, &frame, 1);
}

void HeadRenderer::RenderBetween(const FrameGeometry& a, const FrameGeometry& b, const BetweenFrame* frames, int count) {
  const cv::Size size = calibration_.camera_size;
  if (between_s_.size() != size) between_s_ = cv::Mat1f(size, kNaN);
  std::vector<Placement> placements;
  for (int k = 0; k < count; ++k) {
    frames[k].image->create(size);
    placements.push_back(Place(*frames[k].scene));
  }
  const RenderOptions& o = options_;
  const float ambient_outer = static_cast<float>(o.ambient);
  std::atomic<int64_t> traced{0};
  // One pass over the two instants' geometry for all the frames (it is the
  // memory traffic, 42 bytes a pixel, that bounds this): per row the
  // interpolated light of every frame (branch-free; an unlit pixel's gain is
  // 0), then exact traces where the instants disagree, then the exposure.
  tbb::parallel_for(tbb::blocked_range<int>(0, size.height), [&](const tbb::blocked_range<int>& rows) {
    int64_t local = 0;
    std::vector<float> values(static_cast<size_t>(size.width) * count);
    std::vector<uint8_t> agree(static_cast<size_t>(size.width));
    for (int y = rows.begin(); y != rows.end(); ++y) {
      const cv::Vec4f* a_shade = a.shade.ptr<cv::Vec4f>(y);
      const cv::Vec4f* b_shade = b.shade.ptr<cv::Vec4f>(y);
      const float* a_depth = a.depth.ptr<float>(y);
      const float* b_depth = b.depth.ptr<float>(y);
      const uint8_t* a_kind = a.kind.ptr<uint8_t>(y);
      const uint8_t* b_kind = b.kind.ptr<uint8_t>(y);
      const float max_jump = static_cast<float>(kMaxLerpDepthMm);
      const float* __restrict__ pa = reinterpret_cast<const float*>(a_shade);
      const float* __restrict__ pb = reinterpret_cast<const float*>(b_shade);
      uint8_t* __restrict__ same = agree.data();
      const int width = size.width;
      for (int x = 0; x < width; ++x)
        same[x] = (a_kind[x] == b_kind[x]) & (std::abs(a_depth[x] - b_depth[x]) <= max_jump);
      for (int k = 0; k < count; ++k) {
        const BetweenFrame& frame = frames[k];
        const PreparedPattern& pattern = *frame.pattern;
        float* __restrict__ out = &values[static_cast<size_t>(k) * width];
        // Locals, not the closure's references (which block vectorising).
        const float wf = static_cast<float>(frame.w), vf = 1.0f - wf, ambient = ambient_outer;
        if (pattern.columns_only) {
          InterpolateRow(pa, pb, pattern.row.data(), vf, wf, ambient, static_cast<float>(pattern.image.cols - 1), width, out);
        } else {
          for (int x = 0; x < width; ++x) {
            const cv::Vec4f& sa = a_shade[x];
            const cv::Vec4f& sb = b_shade[x];
            const float albedo = vf * sa[0] + wf * sb[0], gain = vf * sa[1] + wf * sb[1];
            out[x] = albedo * (ambient + gain * SamplePattern(pattern.image, vf * sa[2] + wf * sb[2], vf * sa[3] + wf * sb[3]));
          }
        }
      }
      for (int x = 0; x < width; ++x) {
        if (same[x]) continue;
        const size_t i = static_cast<size_t>(y) * width + x;
        float& warm = between_s_(y, x);
        if (std::isnan(warm)) warm = head_s_(y, x);
        for (int k = 0; k < count; ++k) {
          const BetweenFrame& frame = frames[k];
          if (!frame.trace_edges) continue;
          const PixelSurface p = Trace(*frame.scene, placements[k], frame.w < 0.5 ? a.shadow : b.shadow, rays_[i], &warm);
          double v = p.albedo * o.ambient;
          if (p.lit) v += p.albedo * o.projector_gain * p.cos_incidence * SamplePattern(frame.pattern->image, p.u, p.v) / 255.0;
          values[static_cast<size_t>(k) * width + x] = static_cast<float>(v);
          ++local;
        }
      }
      for (int k = 0; k < count; ++k)
        Expose(&values[static_cast<size_t>(k) * width], RowState(frames[k].seed, y), width, frames[k].image->ptr<uint8_t>(y));
    }
    traced += local;
  });
  traced_ = traced;
}

void HeadRenderer::TruthFromGeometry(const FrameGeometry& g, HeadTruth* truth) const {
  GroundTruth& gt = truth->truth;
  const cv::Size size = g.kind.size();
  gt.points_mm.create(size);
  gt.lit.create(size);
  gt.primitive.create(size);
  truth->material.create(size);
  truth->albedo.create(size);
  g.surface_xy.copyTo(truth->surface_xy);
  tbb::parallel_for(tbb::blocked_range<int>(0, size.height), [&](const tbb::blocked_range<int>& rows) {
    for (int y = rows.begin(); y != rows.end(); ++y)
      for (int x = 0; x < size.width; ++x) {
        const uint8_t kind = g.kind(y, x), material = kind & 15;
        gt.points_mm(y, x) = cv::Vec3f(g.depth(y, x) * rays_[static_cast<size_t>(y) * size.width + x]);
        gt.lit(y, x) = kind >= 16 ? 255 : 0;
        gt.primitive(y, x) = material == static_cast<uint8_t>(Material::kNone) ? 0 : 1;
        truth->material(y, x) = material;
        truth->albedo(y, x) = g.shade(y, x)[0];
      }
  });
  MarkEdges(&gt);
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
        const PixelSurface p = Trace(scene, placement_, shadow_, pinhole_rays_[static_cast<size_t>(y) * size.width + x], &truth_s_(y, x));
        gt.points_mm(y, x) = cv::Vec3f(p.point);
        gt.lit(y, x) = p.lit ? 255 : 0;
        gt.primitive(y, x) = p.on_head ? 1 : 0;
        truth->material(y, x) = static_cast<uint8_t>(p.material);
        truth->albedo(y, x) = static_cast<float>(p.albedo);
        truth->surface_xy(y, x) = IsSkin(p.material) ? cv::Vec2f(p.material_xy) : cv::Vec2f(kNaN, kNaN);
      }
  });
  MarkEdges(&gt);
}

}  // namespace articula::sim
