// The head renderer's common case a row at a time, in single precision and
// without branches so that the compiler vectorises it (with AVX2 gathers
// where the build allows them: ARTICULA_GATHER_FLAGS): a camera ray whose
// warm start reaches the surface within three Newton steps, at a point the
// map's slope bound proves unhidden (HeadRenderer::HitHead's proof), shaded
// as HeadRenderer::Trace shades it. Every other ray (no warm start, Newton
// not settled, the proof failing) is flagged for the exact double-precision
// path. Hand-written: no packaged library intersects rays with a height map.
#pragma once

#include <cstdint>

namespace articula::sim {

// One instant, in single precision.
struct RowKernelFrame {
  // The head's placement: head_from_cam (row-major), the camera centre in
  // head coordinates, cam_from_head (for normals).
  float head_from_cam[9], camera_in_head[3], cam_from_head[9];
  // The height map (HeightMap): depth and albedo samples, strides in floats.
  const float* z = nullptr;
  const float* albedo = nullptr;
  int cols = 0, rows = 0, stride = 0;
  float x0 = 0, y0 = 0, inv_step = 0;
  // Its slope bounds per kSlopeTile tile (reach 12 mm and 4 mm).
  const float* slope_far = nullptr;
  const float* slope_near = nullptr;
  int tile_cols = 0, tile_rows = 0, tile_stride = 0;
  float inv_tile = 0;          // 1 / (samples per tile)
  float reach_far2 = 0, reach_near2 = 0;  // squared reaches, mm^2
  // The projector: proj_from_cam, its intrinsics and size, its centre in
  // the camera frame, and the head's projector-view depth map.
  float proj_from_cam[9], proj_translation[3];
  float k00 = 0, k01 = 0, k02 = 0, k11 = 0, k12 = 0, proj_width = 0, proj_height = 0;
  float projector_centre[3];
  const float* shadow = nullptr;
  int shadow_cols = 0, shadow_rows = 0, shadow_stride = 0;
  float inv_shadow_scale = 0;
  float gain = 0;              // projector_gain / 255
};

// Per-pixel results of a row span (arrays of its length).
struct RowKernelOut {
  float* s;         // hit parameter along the ray (its depth: rays have z = 1)
  float* albedo;
  float* gain;      // gain * cos(incidence) where lit, else 0
  float* u;
  float* v;
  int32_t* sample;  // index of the nearest map sample (row * stride + col)
  uint8_t* lit;
  uint8_t* settled; // 1: all above is set; 0: take the exact path
};

// Rays (x, y, 1) in the camera frame; warm: the extrapolated hit parameter,
// NaN for none.
void TraceRowWarm(const RowKernelFrame& f, const float* ray_x, const float* ray_y, const float* warm, int n,
                  const RowKernelOut& out);

// Projector rays for the shadow map, o + s d in head coordinates with d =
// d0 + i d_step for texel i of the span: s where settled (Newton from the
// warm start and the slope-bound proof, as for camera rays).
void TraceShadowRowWarm(const RowKernelFrame& f, const float origin[3], const float d0[3], const float d_step[3],
                        const float* warm, int n, float* s, uint8_t* settled);

}  // namespace articula::sim
