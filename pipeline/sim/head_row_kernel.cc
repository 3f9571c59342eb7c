#include "pipeline/sim/head_row_kernel.h"

#include <cmath>

namespace articula::sim {

namespace {

// The bilinear depth and gradient of the map at (px, py), as
// HeightMap::DepthAndGradient; false outside the map or next to a hole
// (a NaN corner makes the value NaN whatever its weight).
inline int Bilinear(const RowKernelFrame& f, const float* __restrict__ map_z, float px, float py, float* z, float* zx,
                     float* zy) {
  float fc = (px - f.x0) * f.inv_step, fr = (py - f.y0) * f.inv_step;
  const int in = (fc >= 0.0f) & (fr >= 0.0f) & (fc < static_cast<float>(f.cols - 1)) & (fr < static_cast<float>(f.rows - 1));
  // Clamped into the map (NaN to 0) rather than selected by `in`: an index
  // chosen by a mask keeps GCC from vectorising the gathers.
  const float c_max = static_cast<float>(f.cols - 2), r_max = static_cast<float>(f.rows - 2);
  fc = fc > 0.0f ? fc : 0.0f;
  fr = fr > 0.0f ? fr : 0.0f;
  fc = fc < c_max ? fc : c_max;
  fr = fr < r_max ? fr : r_max;
  const int c = static_cast<int>(fc), r = static_cast<int>(fr);
  const float u = fc - static_cast<float>(c), v = fr - static_cast<float>(r);
  const int i = r * f.stride + c;
  const float a = map_z[i], b = map_z[i + 1], cc = map_z[i + f.stride], d = map_z[i + f.stride + 1];
  *z = (1 - v) * ((1 - u) * a + u * b) + v * ((1 - u) * cc + u * d);
  *zx = ((1 - v) * (b - a) + v * (d - cc)) * f.inv_step;
  *zy = ((1 - u) * (cc - a) + u * (d - b)) * f.inv_step;
  return in & static_cast<int>(*z == *z);
}

// Newton from the warm start *s_io along o + s d (head frame) and the
// slope-bound proof, as HitHead: 1 where the ray is settled (*s_io, *zx and
// *zy then hold the hit and the surface gradient there).
inline int Settle(const RowKernelFrame& f, const float* __restrict__ map_z, const float* __restrict__ slope_near,
                  const float* __restrict__ slope_far, float ox, float oy, float oz, float dx, float dy, float dz,
                  float* s_io, float* zx_out, float* zy_out) {
  float s = *s_io;
  int alive = s == s;  // a warm start
  s = alive != 0 ? s : 0.0f;
  int converged = 0;
  float zx = 0, zy = 0;
  // Newton as HitHead: done when the point is within 5 micrometres of the
  // surface; a step off the map, or along a surface parallel to the ray,
  // ends it (the exact path then decides).
#pragma GCC unroll 3
  for (int k = 0; k < 3; ++k) {
    float z = 0, gx = 0, gy = 0;
    const int in = Bilinear(f, map_z, ox + s * dx, oy + s * dy, &z, &gx, &gy);
    const float value = oz + s * dz - z, slope = dz - (gx * dx + gy * dy);
    const int now = alive & (1 - converged) & in & static_cast<int>(std::fabs(value) < 0.005f);
    const int step = alive & (1 - converged) & (1 - now) & in & static_cast<int>(std::fabs(slope) >= 1e-6f);
    alive = alive & (converged | now | step);
    zx = now != 0 ? gx : zx;
    zy = now != 0 ? gy : zy;
    converged = converged | now;
    // A multiplied step (not a selected one): GCC would otherwise reuse
    // the last lookup where the step is 0, which it cannot vectorise.
    s -= value / (step != 0 ? slope : 1.0f) * static_cast<float>(step);
  }
  // The slope-bound proof that nothing nearer hides the hit (HitHead).
  const float px = ox + s * dx, py = oy + s * dy;
  const float inv_dz = 1.0f / dz;
  const float lateral2 = (dx * dx + dy * dy) * inv_dz * inv_dz;
  float tc = (px - f.x0) * f.inv_step * f.inv_tile, tr = (py - f.y0) * f.inv_step * f.inv_tile;
  const int tile_in = (tc >= 0.0f) & (tr >= 0.0f) & (tc < static_cast<float>(f.tile_cols)) &
                      (tr < static_cast<float>(f.tile_rows));
  const float tc_max = static_cast<float>(f.tile_cols - 1), tr_max = static_cast<float>(f.tile_rows - 1);
  tc = tc > 0.0f ? tc : 0.0f;
  tr = tr > 0.0f ? tr : 0.0f;
  tc = tc < tc_max ? tc : tc_max;
  tr = tr < tr_max ? tr : tr_max;
  const int ti = static_cast<int>(tr) * f.tile_stride + static_cast<int>(tc);
  const float bound_near = slope_near[ti], bound_far = slope_far[ti];
  const float bound = lateral2 * 900.0f <= f.reach_near2 ? bound_near : bound_far;
  const int clear = tile_in & static_cast<int>(lateral2 * 900.0f < f.reach_far2) &
                    static_cast<int>(bound * bound * lateral2 < 0.81f);
  *s_io = s;
  *zx_out = zx;
  *zy_out = zy;
  return alive & converged & clear;
}

// The loop, with every array a restrict parameter (GCC honours restrict on
// parameters, not on locals) and the frame a local copy: the compiler then
// keeps the constants in registers and gathers without fearing that the
// stores alias them.
__attribute__((noinline)) void Kernel(const RowKernelFrame f, const float* __restrict__ map_z,
                                      const float* __restrict__ map_albedo, const float* __restrict__ slope_far,
                                      const float* __restrict__ slope_near, const float* __restrict__ shadow,
                                      const float* __restrict__ ray_x, const float* __restrict__ ray_y,
                                      const float* __restrict__ warm, int n, float* __restrict__ out_s,
                                      float* __restrict__ out_albedo, float* __restrict__ out_gain,
                                      float* __restrict__ out_u, float* __restrict__ out_v,
                                      int32_t* __restrict__ out_sample, uint8_t* __restrict__ out_lit,
                                      uint8_t* __restrict__ out_settled) {
  const float* rt = f.head_from_cam;
  const float* rc = f.cam_from_head;
  const float* rp = f.proj_from_cam;
  for (int i = 0; i < n; ++i) {
    const float rx = ray_x[i], ry = ray_y[i];
    const float dx = rt[0] * rx + rt[1] * ry + rt[2];
    const float dy = rt[3] * rx + rt[4] * ry + rt[5];
    const float dz = rt[6] * rx + rt[7] * ry + rt[8];
    float s = warm[i], zx = 0, zy = 0;
    const int settled = Settle(f, map_z, slope_near, slope_far, f.camera_in_head[0], f.camera_in_head[1],
                               f.camera_in_head[2], dx, dy, dz, &s, &zx, &zy);
    const float px = f.camera_in_head[0] + s * dx, py = f.camera_in_head[1] + s * dy;
    // The bilinear surface's normal at the hit, in the camera frame.
    const float inv_len = 1.0f / std::sqrt(zx * zx + zy * zy + 1.0f);
    const float nhx = zx * inv_len, nhy = zy * inv_len, nhz = -inv_len;
    const float nx = rc[0] * nhx + rc[1] * nhy + rc[2] * nhz;
    const float ny = rc[3] * nhx + rc[4] * nhy + rc[5] * nhz;
    const float nz = rc[6] * nhx + rc[7] * nhy + rc[8] * nhz;
    // The nearest sample (HeightMap::Surface).
    float sc = (px - f.x0) * f.inv_step + 0.5f, sr = (py - f.y0) * f.inv_step + 0.5f;
    sc = sc > 0.0f ? sc : 0.0f;
    sr = sr > 0.0f ? sr : 0.0f;
    sc = sc < static_cast<float>(f.cols - 1) ? sc : static_cast<float>(f.cols - 1);
    sr = sr < static_cast<float>(f.rows - 1) ? sr : static_cast<float>(f.rows - 1);
    const int sample = static_cast<int>(sr) * f.stride + static_cast<int>(sc);
    // The projector's view of the camera-frame point s * (rx, ry, 1).
    const float X = s * rx, Y = s * ry, Z = s;
    const float q0 = rp[0] * X + rp[1] * Y + rp[2] * Z + f.proj_translation[0];
    const float q1 = rp[3] * X + rp[4] * Y + rp[5] * Z + f.proj_translation[1];
    const float q2 = rp[6] * X + rp[7] * Y + rp[8] * Z + f.proj_translation[2];
    // Behind the projector (q2 <= 0) u and v are meaningless and reported
    // as 0, unlit (Trace); computed regardless, selected at the end.
    const int front = q2 > 0.0f;
    const float inv_q2 = 1.0f / (q2 > 1e-3f ? q2 : 1e-3f);
    const float u = (f.k00 * q0 + f.k01 * q1) * inv_q2 + f.k02;
    const float v = f.k11 * q1 * inv_q2 + f.k12;
    const int on_pattern = front & static_cast<int>(u >= -0.5f) & static_cast<int>(v >= -0.5f) &
                           static_cast<int>(u <= f.proj_width - 0.5f) & static_cast<int>(v <= f.proj_height - 0.5f);
    const float sh_c_max = static_cast<float>(f.shadow_cols - 1), sh_r_max = static_cast<float>(f.shadow_rows - 1);
    float shc = (u + 0.5f) * f.inv_shadow_scale, shr = (v + 0.5f) * f.inv_shadow_scale;
    shc = shc > 0.0f ? shc : 0.0f;
    shr = shr > 0.0f ? shr : 0.0f;
    shc = shc < sh_c_max ? shc : sh_c_max;
    shr = shr < sh_r_max ? shr : sh_r_max;
    // Lit unless the head is nearer the projector along this ray (2 mm: the
    // shadow map's coarser sampling), as Trace.
    const int shadowed = q2 > shadow[static_cast<int>(shr) * f.shadow_stride + static_cast<int>(shc)] + 2.0f;
    const float lx = f.projector_centre[0] - X, ly = f.projector_centre[1] - Y, lz = f.projector_centre[2] - Z;
    const float cos_in = (nx * lx + ny * ly + nz * lz) / std::sqrt(lx * lx + ly * ly + lz * lz);
    const int lit = on_pattern & (1 - shadowed) & static_cast<int>(cos_in > 0.0f);
    out_s[i] = s;
    out_albedo[i] = map_albedo[sample];
    out_gain[i] = lit != 0 ? f.gain * cos_in : 0.0f;
    out_u[i] = front != 0 ? u : 0.0f;
    out_v[i] = front != 0 ? v : 0.0f;
    out_sample[i] = sample;
    out_lit[i] = static_cast<uint8_t>(lit);
    out_settled[i] = static_cast<uint8_t>(settled);
  }
}

__attribute__((noinline)) void ShadowKernel(const RowKernelFrame f, const float* __restrict__ map_z,
                                            const float* __restrict__ slope_far, const float* __restrict__ slope_near,
                                            const float origin[3], const float d0[3], const float d_step[3],
                                            const float* __restrict__ warm, int n, float* __restrict__ out_s,
                                            uint8_t* __restrict__ out_settled) {
  const float ox = origin[0], oy = origin[1], oz = origin[2];
  const float ax = d0[0], ay = d0[1], az = d0[2], bx = d_step[0], by = d_step[1], bz = d_step[2];
  for (int i = 0; i < n; ++i) {
    const float fi = static_cast<float>(i);
    float s = warm[i], zx = 0, zy = 0;
    const int settled = Settle(f, map_z, slope_near, slope_far, ox, oy, oz, ax + fi * bx, ay + fi * by, az + fi * bz, &s,
                               &zx, &zy);
    out_s[i] = s;
    out_settled[i] = static_cast<uint8_t>(settled);
  }
}

}  // namespace

void TraceShadowRowWarm(const RowKernelFrame& f, const float origin[3], const float d0[3], const float d_step[3],
                        const float* warm, int n, float* s, uint8_t* settled) {
  ShadowKernel(f, f.z, f.slope_far, f.slope_near, origin, d0, d_step, warm, n, s, settled);
}

void TraceRowWarm(const RowKernelFrame& f, const float* ray_x, const float* ray_y, const float* warm, int n,
                  const RowKernelOut& o) {
  Kernel(f, f.z, f.albedo, f.slope_far, f.slope_near, f.shadow, ray_x, ray_y, warm, n, o.s, o.albedo, o.gain, o.u, o.v,
         o.sample, o.lit, o.settled);
}

}  // namespace articula::sim
