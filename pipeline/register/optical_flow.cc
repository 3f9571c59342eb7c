#include "pipeline/register/optical_flow.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace articula::reg {
namespace {

// Rows per TBB task: a row costs about a microsecond, so smaller tasks would
// be mostly scheduling.
constexpr int kRowGrain = 8;

template <typename Body>
void ForRows(int rows, const Body& body) {
  tbb::parallel_for(tbb::blocked_range<int>(0, rows, kRowGrain), [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y < r.end(); ++y) body(y);
  });
}

// One pyramid level: both images and the reference's per-level terms, as
// planes of floats (the per-cell loops below vectorise over them).
struct Level {
  cv::Size size;
  cv::Mat1f ref0, ref1;            // the reference's channels (invalid: 0)
  cv::Mat1b ref_ok;                // 255 where the reference and its 3x3 gradient support are valid
  cv::Mat1f gx0, gy0, gx1, gy1;    // its gradients, grey levels per cell; 0 where not ref_ok
  cv::Mat1f t11, t12, t22;         // their products summed over both channels
  cv::Mat1f frame0, frame1, frame_valid;  // the frame's channels and validity (0 or 1)
};

// Validity-premultiplied image (c0 m, c1 m, m): pyrDown of it, divided by its
// third channel, is the average over the valid cells only.
cv::Mat3f Premultiplied(const cv::Mat2f& image, const cv::Mat1b& valid) {
  cv::Mat3f out(image.size());
  ForRows(image.rows, [&](int y) {
    const cv::Vec2f* in = image[y];
    const uint8_t* v = valid[y];
    cv::Vec3f* o = out[y];
    for (int x = 0; x < image.cols; ++x) {
      // A NaN or infinity in an invalid cell must not leak through 0 * NaN.
      o[x] = v[x] ? cv::Vec3f(in[x][0], in[x][1], 1.f) : cv::Vec3f(0.f, 0.f, 0.f);
    }
  });
  return out;
}

// From premultiplied to planes (c0, c1, valid 0/1): a cell is valid when at
// least half of the Gaussian weight under it was.
void Normalise(const cv::Mat3f& pre, cv::Mat1f* c0, cv::Mat1f* c1, cv::Mat1f* valid) {
  c0->create(pre.size());
  c1->create(pre.size());
  valid->create(pre.size());
  ForRows(pre.rows, [&](int y) {
    const cv::Vec3f* p = pre[y];
    float* o0 = (*c0)[y];
    float* o1 = (*c1)[y];
    float* ov = (*valid)[y];
    for (int x = 0; x < pre.cols; ++x) {
      const float m = p[x][2];
      const float inv = m > 1e-3f ? 1.f / m : 0.f;
      o0[x] = p[x][0] * inv;
      o1[x] = p[x][1] * inv;
      ov[x] = m >= 0.5f ? 1.f : 0.f;
    }
  });
}

void BuildLevel(const cv::Mat3f& ref_pre, const cv::Mat3f& frame_pre, Level* level) {
  const cv::Size size = ref_pre.size();
  level->size = size;
  cv::Mat1f ref_valid;
  Normalise(ref_pre, &level->ref0, &level->ref1, &ref_valid);
  Normalise(frame_pre, &level->frame0, &level->frame1, &level->frame_valid);
  cv::Mat1b valid = ref_valid > 0.5f;
  // A gradient is trusted only where its whole 3x3 support is valid.
  cv::erode(valid, level->ref_ok, cv::Mat(), cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  // Scharr's 3x3 derivative, divided by its weight sum (32), is the gradient
  // in grey levels per cell, with less orientation error than Sobel's.
  cv::Scharr(level->ref0, level->gx0, CV_32F, 1, 0, 1.0 / 32, 0, cv::BORDER_REPLICATE);
  cv::Scharr(level->ref0, level->gy0, CV_32F, 0, 1, 1.0 / 32, 0, cv::BORDER_REPLICATE);
  cv::Scharr(level->ref1, level->gx1, CV_32F, 1, 0, 1.0 / 32, 0, cv::BORDER_REPLICATE);
  cv::Scharr(level->ref1, level->gy1, CV_32F, 0, 1, 1.0 / 32, 0, cv::BORDER_REPLICATE);
  level->t11.create(size);
  level->t12.create(size);
  level->t22.create(size);
  ForRows(size.height, [&](int y) {
    float *gx0 = level->gx0[y], *gy0 = level->gy0[y], *gx1 = level->gx1[y], *gy1 = level->gy1[y];
    const uint8_t* ok = level->ref_ok[y];
    float *t11 = level->t11[y], *t12 = level->t12[y], *t22 = level->t22[y];
    for (int x = 0; x < size.width; ++x) {
      // Untrusted gradients are zeroed, so that those cells add nothing to
      // any window's sums.
      const float use = ok[x] ? 1.f : 0.f;
      gx0[x] *= use;
      gy0[x] *= use;
      gx1[x] *= use;
      gy1[x] *= use;
      t11[x] = use * (gx0[x] * gx0[x] + gx1[x] * gx1[x]);
      t12[x] = use * (gx0[x] * gy0[x] + gx1[x] * gy1[x]);
      t22[x] = use * (gy0[x] * gy0[x] + gy1[x] * gy1[x]);
    }
  });
}

// One row of window sums: out[x] = the sum of in[x - R .. x + R], in padded.
template <int R>
void RowWindowSum(const float* __restrict in, int w, float* __restrict out) {
  for (int x = 0; x < w; ++x) {
    float sum = in[x - R];
    for (int d = -R + 1; d <= R; ++d) sum += in[x + d];
    out[x] = sum;
  }
}

void RowWindowSum(const float* __restrict in, int w, int r, float* __restrict out) {
  switch (r) {
    case 1: return RowWindowSum<1>(in, w, out);
    case 2: return RowWindowSum<2>(in, w, out);
    case 3: return RowWindowSum<3>(in, w, out);
    default:
      for (int x = 0; x < w; ++x) {
        float sum = 0.f;
        for (int d = -r; d <= r; ++d) sum += in[x + d];
        out[x] = sum;
      }
  }
}

void AddRow(const float* __restrict in, int w, float* __restrict sum) {
  for (int x = 0; x < w; ++x) sum[x] += in[x];
}

// Sums of N planes over a (2 r + 1)^2 window (zero outside the image), row
// by row: `row(y, sums)` gets each row's N sums. Separable, and per row, so
// the sums never make a full image. (cv::boxFilter does the same a plane at
// a time, several times slower on these sizes: it accumulates in double.)
template <size_t N, typename RowOp>
void WindowSums(const std::array<const cv::Mat1f*, N>& planes, int r, const RowOp& row) {
  const int w = planes[0]->cols, h = planes[0]->rows;
  tbb::parallel_for(tbb::blocked_range<int>(0, h, kRowGrain), [&](const tbb::blocked_range<int>& range) {
    // Per thread, reused: vertical sums padded by r zeros each side, then the window sums.
    thread_local std::vector<float> buffer;
    const size_t padded = static_cast<size_t>(w + 2 * r);
    buffer.assign(N * (padded + static_cast<size_t>(w)), 0.f);
    std::array<float*, N> vertical, sums;
    for (size_t c = 0; c < N; ++c) {
      vertical[c] = buffer.data() + c * padded + static_cast<size_t>(r);
      sums[c] = buffer.data() + N * padded + c * static_cast<size_t>(w);
    }
    for (int y = range.begin(); y < range.end(); ++y) {
      const int y0 = std::max(0, y - r), y1 = std::min(h - 1, y + r);
      for (size_t c = 0; c < N; ++c) {
        float* v = vertical[c];
        std::copy_n((*planes[c])[y0], w, v);
        for (int yy = y0 + 1; yy <= y1; ++yy) AddRow((*planes[c])[yy], w, v);
        RowWindowSum(v, w, r, sums[c]);
      }
      row(y, sums);
    }
  });
}

// Per-level scratch, reused across iterations.
struct Scratch {
  cv::Mat1f a11, a12, a22, b1, b2;  // per cell, for the window sums
  cv::Mat1f weight, inverse_weight_sum, wfx, wfy, anchor_x, anchor_y;
};

// One row of the per-cell terms of the window cost (see SolveLevel): the
// frame sampled bilinearly at each cell's flow, the residual of both
// channels, and the tensor and right-hand side, zero where the sample or the
// reference is not valid. Planes, because the frame interleaved and AVX2
// gathers (GCC's use_gather) both measure slower (docs/PERFORMANCE.md,
// "Tuning history"). Vectorised (gathers) when nothing aliases.
void SampleRow(const Level& level, int y, float x_clamp, float y_clamp, const float* __restrict flow_x,
               const float* __restrict flow_y, float* __restrict a11, float* __restrict a12, float* __restrict a22,
               float* __restrict b1, float* __restrict b2) {
  const int w = level.size.width;
  const float x_max = static_cast<float>(w - 1), y_max = static_cast<float>(level.size.height - 1);
  const float* __restrict r0 = level.ref0[y];
  const float* __restrict r1 = level.ref1[y];
  const float* __restrict gx0 = level.gx0[y];
  const float* __restrict gy0 = level.gy0[y];
  const float* __restrict gx1 = level.gx1[y];
  const float* __restrict gy1 = level.gy1[y];
  const float* __restrict t11 = level.t11[y];
  const float* __restrict t12 = level.t12[y];
  const float* __restrict t22 = level.t22[y];
  const float* __restrict f0 = level.frame0[0];
  const float* __restrict f1 = level.frame1[0];
  const float* __restrict fv = level.frame_valid[0];
  for (int x = 0; x < w; ++x) {
    const float px = static_cast<float>(x) + flow_x[x], py = static_cast<float>(y) + flow_y[x];
    // Bitwise &: a short-circuit && is a branch, and the loop would not vectorise.
    const bool inside = (px >= 0.f) & (py >= 0.f) & (px <= x_max) & (py <= y_max);
    const float cx = std::min(std::max(px, 0.f), x_clamp), cy = std::min(std::max(py, 0.f), y_clamp);
    const int ix = static_cast<int>(cx), iy = static_cast<int>(cy);
    const float ax = cx - static_cast<float>(ix), ay = cy - static_cast<float>(iy);
    const int i = iy * w + ix;
    const float w00 = (1.f - ax) * (1.f - ay), w01 = ax * (1.f - ay), w10 = (1.f - ax) * ay, w11 = ax * ay;
    const float v = w00 * fv[i] + w01 * fv[i + 1] + w10 * fv[i + w] + w11 * fv[i + w + 1];
    const float s0 = w00 * f0[i] + w01 * f0[i + 1] + w10 * f0[i + w] + w11 * f0[i + w + 1];
    const float s1 = w00 * f1[i] + w01 * f1[i + 1] + w10 * f1[i + w] + w11 * f1[i + w + 1];
    // All four frame cells under the sample valid (the reference's
    // gradients and tensor are already 0 where it is not).
    const float use = inside & (v > 0.999f) ? 1.f : 0.f;
    const float e0 = (s0 - r0[x]) * use, e1 = (s1 - r1[x]) * use;
    const float c11 = t11[x] * use, c12 = t12[x] * use, c22 = t22[x] * use;
    a11[x] = c11;
    a12[x] = c12;
    a22[x] = c22;
    b1[x] = c11 * flow_x[x] + c12 * flow_y[x] - (gx0[x] * e0 + gx1[x] * e1);
    b2[x] = c12 * flow_x[x] + c22 * flow_y[x] - (gy0[x] * e0 + gy1[x] * e1);
  }
}

// One row of the solve (see SolveLevel) from the window sums: where the
// tensor's smaller eigenvalue reaches min_sum_eigen, the flow moves to the
// window's least-squares minimum, by at most sqrt(max_step2).
void SolveRow(int w, const std::array<float*, 5>& sum, const uint8_t* __restrict ok, float min_sum_eigen,
              float max_step2, float* __restrict flow_x, float* __restrict flow_y, uint8_t* __restrict confident) {
  const float* __restrict s11 = sum[0];
  const float* __restrict s12 = sum[1];
  const float* __restrict s22 = sum[2];
  const float* __restrict r1 = sum[3];
  const float* __restrict r2 = sum[4];
  for (int x = 0; x < w; ++x) {
    const float a11 = s11[x], a12 = s12[x], a22 = s22[x];
    const float half_diff = 0.5f * (a11 - a22);
    const float eigen = 0.5f * (a11 + a22) - std::sqrt(half_diff * half_diff + a12 * a12);
    const bool good = (ok[x] != 0) & (eigen >= min_sum_eigen);
    confident[x] = good ? 255 : 0;
    const float inv_det = good ? 1.f / (a11 * a22 - a12 * a12) : 0.f;
    const float dx = (a22 * r1[x] - a12 * r2[x]) * inv_det - flow_x[x];
    const float dy = (a11 * r2[x] - a12 * r1[x]) * inv_det - flow_y[x];
    const float step2 = dx * dx + dy * dy;
    const float k = step2 > max_step2 ? std::sqrt(max_step2 / step2) : 1.f;
    flow_x[x] += good ? dx * k : 0.f;
    flow_y[x] += good ? dy * k : 0.f;
  }
}

// Iterations of the windowed two-channel solve at one level; the flow
// (fx, fy) in that level's cells. Sets `confident` to the last iteration's
// confident cells.
//
// The frame is sampled once per iteration, each cell at its own flow u_y,
// but cell x's window cost is about x's flow u: the sum over y in the window
// of (e_y(u_y) + g_y . (u - u_y))^2, each residual carried linearly from
// u_y to u (e the frame's sample less the reference, both channels; g the
// reference's gradient). Its minimum is u = A^-1 sum_y (T_y u_y - g_y e_y),
// with T_y = g_y g_y^T and A their window sum: five window-summed planes.
// (Taking the window's residuals as they are, each at its own flow, and
// solving for an increment to u_x, feeds back the differences between
// neighbours' flows: high-frequency noise in the flow then grows with every
// iteration; docs/PERFORMANCE.md, "Tuning history".)
void SolveLevel(const Level& level, const FlowOptions& options, int iterations, double min_eigen, cv::Mat1f* fx,
                cv::Mat1f* fy, cv::Mat1b* confident, Scratch* s) {
  const int w = level.size.width, h = level.size.height;
  const float min_sum_eigen = static_cast<float>(min_eigen * options.window_px * options.window_px);
  const float max_step2 = static_cast<float>(options.max_step_px * options.max_step_px);
  confident->create(level.size);
  for (cv::Mat1f* m : {&s->a11, &s->a12, &s->a22, &s->b1, &s->b2}) m->create(level.size);
  // Samples are clamped below the last cell, so that their right and lower neighbours exist.
  const float x_clamp = std::nextafter(static_cast<float>(w - 1), 0.f);
  const float y_clamp = std::nextafter(static_cast<float>(h - 1), 0.f);
  for (int it = 0; it < iterations; ++it) {
    ForRows(h, [&](int y) {
      SampleRow(level, y, x_clamp, y_clamp, (*fx)[y], (*fy)[y], s->a11[y], s->a12[y], s->a22[y], s->b1[y],
                s->b2[y]);
    });
    WindowSums<5>({&s->a11, &s->a12, &s->a22, &s->b1, &s->b2}, options.window_px / 2,
                  [&](int y, const std::array<float*, 5>& sum) {
                    SolveRow(w, sum, level.ref_ok[y], min_sum_eigen, max_step2, (*fx)[y], (*fy)[y],
                             (*confident)[y]);
                  });
  }
}

// Low-contrast cells take the confidence-weighted average of the flow over
// their window, repeatedly (Jacobi); confident cells keep their solved flow.
void Relax(const cv::Mat1b& confident, const FlowOptions& options, int passes, cv::Mat1f* fx, cv::Mat1f* fy,
           Scratch* s) {
  if (passes == 0) return;
  const cv::Size size = fx->size();
  const int r = options.window_px / 2;
  const float low = static_cast<float>(options.relax_low_weight);
  const float anchor = static_cast<float>(options.relax_anchor);
  s->weight.create(size);
  s->inverse_weight_sum.create(size);
  s->wfx.create(size);
  s->wfy.create(size);
  ForRows(size.height, [&](int y) {
    const uint8_t* c = confident[y];
    float* w = s->weight[y];
    for (int x = 0; x < size.width; ++x) w[x] = c[x] ? 1.f : low;
  });
  WindowSums<1>({&s->weight}, r, [&](int y, const std::array<float*, 1>& sum) {
    float* inv = s->inverse_weight_sum[y];
    for (int x = 0; x < size.width; ++x) inv[x] = 1.f / (sum[0][x] + anchor);  // > 0: every window holds its own cell
  });
  fx->copyTo(s->anchor_x);
  fy->copyTo(s->anchor_y);
  for (int pass = 0; pass < passes; ++pass) {
    ForRows(size.height, [&](int y) {
      const float *w = s->weight[y], *flow_x = (*fx)[y], *flow_y = (*fy)[y];
      float *wfx = s->wfx[y], *wfy = s->wfy[y];
      for (int x = 0; x < size.width; ++x) {
        wfx[x] = w[x] * flow_x[x];
        wfy[x] = w[x] * flow_y[x];
      }
    });
    WindowSums<2>({&s->wfx, &s->wfy}, r, [&](int y, const std::array<float*, 2>& sum) {
      const uint8_t* c = confident[y];
      const float* inv = s->inverse_weight_sum[y];
      float *flow_x = (*fx)[y], *flow_y = (*fy)[y];
      const float *ax = s->anchor_x[y], *ay = s->anchor_y[y];
      for (int x = 0; x < size.width; ++x) {
        flow_x[x] = c[x] ? flow_x[x] : (sum[0][x] + anchor * ax[x]) * inv[x];
        flow_y[x] = c[x] ? flow_y[x] : (sum[1][x] + anchor * ay[x]) * inv[x];
      }
    });
  }
}

Status CheckInputs(const cv::Mat& reference, const cv::Mat& reference_valid, const cv::Mat& frame,
                   const cv::Mat& frame_valid, const cv::Mat* initial, const FlowOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) return Status::Error(error);
  const auto size_text = [](const cv::Mat& m) {
    return std::to_string(m.cols) + "x" + std::to_string(m.rows);
  };
  if (reference.empty()) return Status::Error("optical flow: the reference image is empty");
  if (reference.type() != CV_32FC2)
    return Status::Error("optical flow: the reference image must be CV_32FC2 (radius, grey)");
  if (frame.type() != CV_32FC2) return Status::Error("optical flow: the frame image must be CV_32FC2 (radius, grey)");
  if (frame.size() != reference.size())
    return Status::Error("optical flow: the frame image is " + size_text(frame) + ", expected the reference's " +
                         size_text(reference));
  if (reference_valid.type() != CV_8UC1 || reference_valid.size() != reference.size())
    return Status::Error("optical flow: the reference validity mask must be 8-bit, one channel, " +
                         size_text(reference) + " (got " + size_text(reference_valid) + ")");
  if (frame_valid.type() != CV_8UC1 || frame_valid.size() != reference.size())
    return Status::Error("optical flow: the frame validity mask must be 8-bit, one channel, " + size_text(reference) +
                         " (got " + size_text(frame_valid) + ")");
  if (initial && (initial->type() != CV_32FC2 || initial->size() != reference.size()))
    return Status::Error("optical flow: the initial flow must be CV_32FC2, " + size_text(reference) + " (got " +
                         size_text(*initial) + ")");
  const int min_side = 2 * options.window_px;
  if (reference.cols < min_side || reference.rows < min_side)
    return Status::Error("optical flow: the images are " + size_text(reference) + ", expected at least " +
                         std::to_string(min_side) + " cells a side (twice window_px)");
  return Status::Ok();
}

}  // namespace

bool FlowOptions::IsValid(std::string* error) const {
  const auto fail = [&](const std::string& what) {
    *error = "optical flow options: " + what;
    return false;
  };
  if (levels < 1 || levels > 10) return fail("levels must be 1..10 (got " + std::to_string(levels) + ")");
  if (warm_levels < 1 || warm_levels > levels)
    return fail("warm_levels must be 1..levels (got " + std::to_string(warm_levels) + ")");
  if (window_px < 3 || window_px % 2 == 0 || window_px > 31)
    return fail("window_px must be odd, 3..31 (got " + std::to_string(window_px) + ")");
  if (iterations < 1) return fail("iterations must be at least 1 (got " + std::to_string(iterations) + ")");
  if (finest_iterations < 1)
    return fail("finest_iterations must be at least 1 (got " + std::to_string(finest_iterations) + ")");
  if (!(min_eigen > 0)) return fail("min_eigen must be > 0 (got " + std::to_string(min_eigen) + ")");
  if (relax_iterations < 0)
    return fail("relax_iterations must be >= 0 (got " + std::to_string(relax_iterations) + ")");
  if (finest_relax_iterations < 0)
    return fail("finest_relax_iterations must be >= 0 (got " + std::to_string(finest_relax_iterations) + ")");
  if (!(relax_anchor >= 0) || !(relax_anchor <= 100))
    return fail("relax_anchor must be in [0, 100] (got " + std::to_string(relax_anchor) + ")");
  if (!(relax_low_weight > 0) || !(relax_low_weight < 1))
    return fail("relax_low_weight must be in (0, 1) (got " + std::to_string(relax_low_weight) + ")");
  if (!(max_step_px > 0)) return fail("max_step_px must be > 0 (got " + std::to_string(max_step_px) + ")");
  return true;
}

Status ComputeFlow(const cv::Mat2f& reference, const cv::Mat1b& reference_valid, const cv::Mat2f& frame,
                   const cv::Mat1b& frame_valid, const cv::Mat2f* initial, const FlowOptions& options,
                   FlowResult* result) {
  const cv::Mat initial_mat = initial ? cv::Mat(*initial) : cv::Mat();
  if (Status s = CheckInputs(reference, reference_valid, frame, frame_valid, initial ? &initial_mat : nullptr,
                             options);
      !s.ok())
    return s;
  if (!result) return Status::Error("optical flow: no result to fill");

  // Levels whose coarsest image still holds two windows a side.
  int levels = initial ? options.warm_levels : options.levels;
  {
    int w = reference.cols, h = reference.rows, n = 1;
    while (n < levels && (w + 1) / 2 >= 2 * options.window_px && (h + 1) / 2 >= 2 * options.window_px) {
      w = (w + 1) / 2;
      h = (h + 1) / 2;
      ++n;
    }
    levels = n;
  }
  const auto at = [](int l) { return static_cast<size_t>(l); };

  std::vector<Level> pyramid(at(levels));
  {
    cv::Mat3f ref_pre = Premultiplied(reference, reference_valid);
    cv::Mat3f frame_pre = Premultiplied(frame, frame_valid);
    for (int l = 0; l < levels; ++l) {
      if (l > 0) {
        cv::pyrDown(ref_pre, ref_pre);
        cv::pyrDown(frame_pre, frame_pre);
      }
      BuildLevel(ref_pre, frame_pre, &pyramid[at(l)]);
    }
  }
  // The starting flow per level (the initial one, or zero), in that level's
  // cells, as planes.
  std::vector<std::array<cv::Mat1f, 2>> start(at(levels));
  for (int l = 0; l < levels; ++l) {
    const cv::Size size = pyramid[at(l)].size;
    for (int c = 0; c < 2; ++c) {
      cv::Mat1f& plane = start[at(l)][static_cast<size_t>(c)];
      if (!initial) {
        plane = cv::Mat1f(size, 0.f);
      } else if (l == 0) {
        cv::extractChannel(*initial, plane, c);
      } else {
        cv::Mat1f down;
        cv::pyrDown(start[at(l - 1)][static_cast<size_t>(c)], down, size);
        plane = down * 0.5;
      }
    }
  }

  Scratch scratch;
  cv::Mat1f fx = start[at(levels - 1)][0].clone(), fy = start[at(levels - 1)][1].clone();
  cv::Mat1b confident;
  for (int l = levels - 1; l >= 0; --l) {
    const Level& level = pyramid[at(l)];
    if (l < levels - 1) {
      // The coarser level's correction to its start, doubled onto this grid.
      cv::Mat1f up_x, up_y;
      cv::pyrUp(fx - start[at(l + 1)][0], up_x, level.size);
      cv::pyrUp(fy - start[at(l + 1)][1], up_y, level.size);
      fx = start[at(l)][0] + up_x * 2.0;
      fy = start[at(l)][1] + up_y * 2.0;
    }
    // The image noise's variance falls about fourfold a level (pyrDown
    // averages it away), and so may the tensor's floor.
    SolveLevel(level, options, l == 0 ? options.finest_iterations : options.iterations,
               options.min_eigen / std::pow(4.0, l), &fx, &fy, &confident, &scratch);
    Relax(confident, options, l == 0 ? options.finest_relax_iterations : options.relax_iterations, &fx, &fy,
          &scratch);
  }
  cv::merge(std::vector<cv::Mat>{fx, fy}, result->flow);
  result->confident = confident;
  result->confident_cells = cv::countNonZero(confident);
  return Status::Ok();
}

}  // namespace articula::reg
