// Optical flow: on a synthetic face map (skin-like sinusoidal texture,
// markers, eyebrows, a smooth radius surface and a uniform lip patch) moved
// by a known smooth displacement of up to 12 cells at the jaw, the flow is
// recovered to a fraction of a cell where there is contrast, the lip patch
// gets its surroundings' motion by relaxation, holes in either image do not
// break it, a warm start holds, and bad inputs are named.
#include "pipeline/register/optical_flow.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace articula::reg {
namespace {

constexpr int kCols = 320, kRows = 400;  // 160 x 200 mm at 0.5 mm a cell
constexpr double kPi = 3.14159265358979323846;
// The lip patch: uniform grey on a plane of radius (the aperture problem in
// both channels), inside the moving region.
const cv::Rect kLips(130, 300, 60, 24);
// Holes: one in the reference (upper face), one in the frame (in the moving region).
const cv::Point2d kRefHole(80, 150), kFrameHole(230, 330);
constexpr double kHoleRadius = 10;

double Smoothstep(double d) { return 1 / (1 + std::exp(-d / 0.5)); }  // a 1-cell-wide edge

// The face map at a continuous cell position: (weighted radius, grey).
cv::Vec2f Scene(double x, double y) {
  // Radius: a cylinder-like fall-off across, a nose, cheeks and a chin (mm,
  // weighted by 4 grey levels per mm).
  const auto bump = [&](double cx, double cy, double s, double a) {
    return a * std::exp(-((x - cx) * (x - cx) + (y - cy) * (y - cy)) / (2 * s * s));
  };
  double r = 80 - 0.0004 * (x - 160) * (x - 160) + bump(160, 200, 22, 18) + bump(90, 230, 30, 6) +
             bump(230, 230, 30, 6) + bump(160, 370, 28, 8) + bump(100, 330, 18, 5) + bump(220, 330, 18, 5);
  double g = 120 + 16 * std::sin(2 * kPi * (0.8 * x + 0.6 * y) / 6) +
             12 * std::sin(2 * kPi * (-0.5 * x + 0.866 * y) / 7 + 1.0);
  // Markers: 3 mm bright dots every 30 cells (in a sheared grid).
  for (int j = 0; j < kRows / 30 + 1; ++j)
    for (int i = 0; i < kCols / 30 + 1; ++i) {
      const double mx = 15 + 30 * i + 7 * (j % 3), my = 15 + 30 * j;
      g += 80 * std::exp(-((x - mx) * (x - mx) + (y - my) * (y - my)) / (2 * 1.5 * 1.5));
    }
  // Eyebrows: dark elliptic bands.
  for (double ex : {100.0, 220.0}) {
    const double d = std::hypot((x - ex) / 35, (y - 110) / 8);
    g -= 70 * (1 - Smoothstep((d - 1) * 8));
  }
  // The lips: uniform grey on a plane of radius, edges one cell wide.
  const double inside = Smoothstep(x - kLips.x) * Smoothstep(kLips.x + kLips.width - x) * Smoothstep(y - kLips.y) *
                        Smoothstep(kLips.y + kLips.height - y);
  const double lip_r = 82 + 0.02 * (y - kLips.y);
  r = inside * lip_r + (1 - inside) * r;
  g = inside * 150 + (1 - inside) * g;
  return cv::Vec2f(static_cast<float>(4 * r), static_cast<float>(g));
}

// The frame-side displacement: the frame shows at q what the reference has
// at q - V(q); smooth, 12 cells down and 3 across at the jaw, zero above.
cv::Vec2d V(double x, double y, double scale) {
  const double k = scale * std::exp(-((x - 160) * (x - 160) + (y - 320) * (y - 320)) / (2 * 45.0 * 45.0));
  return {3 * k, 12 * k};
}

// The truth per reference cell p: the u with p + u = q and q - V(q) = p,
// that is u = V(p + u), by fixed-point iteration (V's slope is at most 0.32
// here, so it contracts).
cv::Mat2f Truth(double scale) {
  cv::Mat2f u(kRows, kCols);
  for (int y = 0; y < kRows; ++y)
    for (int x = 0; x < kCols; ++x) {
      cv::Vec2d d(0, 0);
      for (int i = 0; i < 30; ++i) d = V(x + d[0], y + d[1], scale);
      u(y, x) = cv::Vec2f(static_cast<float>(d[0]), static_cast<float>(d[1]));
    }
  return u;
}

struct Pair {
  cv::Mat2f reference, frame, truth;
  cv::Mat1b reference_valid, frame_valid;
};

// Rendered analytically (no resampling blur), 2 grey levels of noise on
// both channels of both images (0.5 mm of radius: worse than the rig's),
// NaN in the holes so that nothing may read them.
Pair MakePair(double scale, unsigned seed) {
  Pair p;
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.f, 2.f);
  p.reference.create(kRows, kCols);
  p.frame.create(kRows, kCols);
  p.reference_valid.create(kRows, kCols);
  p.frame_valid.create(kRows, kCols);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int y = 0; y < kRows; ++y)
    for (int x = 0; x < kCols; ++x) {
      const cv::Vec2d v = V(x, y, scale);
      const bool ref_ok = std::hypot(x - kRefHole.x, y - kRefHole.y) > kHoleRadius;
      const bool frame_ok = std::hypot(x - kFrameHole.x, y - kFrameHole.y) > kHoleRadius;
      p.reference(y, x) = ref_ok ? Scene(x, y) + cv::Vec2f(noise(rng), noise(rng)) : cv::Vec2f(nan, nan);
      p.frame(y, x) = frame_ok ? Scene(x - v[0], y - v[1]) + cv::Vec2f(noise(rng), noise(rng)) : cv::Vec2f(nan, nan);
      p.reference_valid(y, x) = ref_ok ? 255 : 0;
      p.frame_valid(y, x) = frame_ok ? 255 : 0;
    }
  p.truth = Truth(scale);
  return p;
}

const Pair& Jaw() {
  static const Pair pair = MakePair(1.0, 7);
  return pair;
}

struct Errors {
  double median = 0, p95 = 0, max = 0;
  int cells = 0;
};

Errors Measure(const cv::Mat2f& flow, const cv::Mat2f& truth, const cv::Mat1b& include) {
  std::vector<double> e;
  for (int y = 0; y < flow.rows; ++y)
    for (int x = 0; x < flow.cols; ++x)
      if (include(y, x)) e.push_back(cv::norm(flow(y, x) - truth(y, x)));
  Errors out;
  out.cells = static_cast<int>(e.size());
  if (e.empty()) return out;
  std::sort(e.begin(), e.end());
  out.median = e[e.size() / 2];
  out.p95 = e[e.size() * 95 / 100];
  out.max = e.back();
  return out;
}

// The cells the windowed cost can determine: valid in the reference, their
// match valid in the frame, at least a window from the image's edge, a hole
// or the lip patch, all three of which are measured on their own.
cv::Mat1b Measurable(const Pair& p) {
  cv::Mat1b m(kRows, kCols, uint8_t{0});
  const int margin = 8;
  for (int y = margin; y < kRows - margin; ++y)
    for (int x = margin; x < kCols - margin; ++x) {
      const double mx = x + p.truth(y, x)[0], my = y + p.truth(y, x)[1];
      if (std::hypot(x - kRefHole.x, y - kRefHole.y) < kHoleRadius + 4) continue;
      if (std::hypot(mx - kFrameHole.x, my - kFrameHole.y) < kHoleRadius + 4) continue;
      if (x > kLips.x - 4 && x < kLips.x + kLips.width + 4 && y > kLips.y - 4 && y < kLips.y + kLips.height + 4)
        continue;
      if (my > kRows - margin) continue;
      m(y, x) = 255;
    }
  return m;
}

void Print(const char* what, const Errors& e) {
  std::printf("%s: %d cells, error median %.3f, p95 %.3f, max %.3f cells\n", what, e.cells, e.median, e.p95, e.max);
}

FlowResult RunFlow(const Pair& p, const cv::Mat2f* initial, const FlowOptions& options = FlowOptions()) {
  FlowResult r;
  const Status s = ComputeFlow(p.reference, p.reference_valid, p.frame, p.frame_valid, initial, options, &r);
  EXPECT_TRUE(s.ok()) << s.message();
  return r;
}

// Noise of 2 grey levels in both images gives a residual of 2.8 per channel;
// against skin-texture gradients of about 10 grey levels per cell over 25
// cells and two channels, least squares leaves about 2.8 / sqrt(25 * 2 *
// 100) = 0.04 cells per axis, a median error of 0.05. Bilinear sampling of
// the frame adds about as much: between cells it loses up to 13 % of the
// 6-cell texture's amplitude (cos(pi / 6)), a residual of a few grey levels
// that varies with the sub-cell position. And the motion varies by up to
// 0.16 cells per cell, so the 5x5 window mixes motions up to 0.3 cells
// either side of its centre's. Hence a median under a tenth of a cell, and a 95th
// percentile (the jaw's steep parts, the markers' and eyebrows' edges) under
// a quarter.
TEST(OpticalFlow, RecoversASmoothJawDisplacement) {
  const Pair& p = Jaw();
  const FlowResult r = RunFlow(p, nullptr);
  ASSERT_EQ(r.flow.size(), p.reference.size());
  const Errors all = Measure(r.flow, p.truth, Measurable(p));
  Print("cold start, measurable cells", all);
  EXPECT_LT(all.median, 0.1);
  EXPECT_LT(all.p95, 0.25);
  // Where the motion is large (over 6 cells), the coarse levels must have
  // found it: an error there of a texture period (6 cells) would be a
  // lock-on to the wrong stripe.
  cv::Mat1b jaw = Measurable(p).clone();
  for (int y = 0; y < kRows; ++y)
    for (int x = 0; x < kCols; ++x)
      if (cv::norm(p.truth(y, x)) < 6) jaw(y, x) = 0;
  const Errors moving = Measure(r.flow, p.truth, jaw);
  Print("cold start, moving over 6 cells", moving);
  EXPECT_GT(moving.cells, 3000);
  EXPECT_LT(moving.median, 0.15);
  EXPECT_LT(moving.max, 1.0);
  std::printf("confident cells: %d of %d\n", r.confident_cells, kRows * kCols);
}

// Speech opens the jaw by up to 10-15 mm (20-30 cells): twice the motion
// above, 24 cells down, with flow gradients of 0.32 cells per cell, found
// from a cold start. The steeper motion widens the errors a little (the
// window mixes motions up to 0.65 cells either side of its centre's). At 30 cells a few cells (under
// 0.5 %) still go up to 5 cells wrong, so the test stops at 24.
TEST(OpticalFlow, RecoversTheLargestJawMotion) {
  const Pair p = MakePair(2.0, 5);
  const FlowResult r = RunFlow(p, nullptr);
  const Errors all = Measure(r.flow, p.truth, Measurable(p));
  Print("cold start, jaw 24 cells", all);
  EXPECT_LT(all.median, 0.1);
  EXPECT_LT(all.p95, 0.3);
  EXPECT_LT(all.max, 1.0);
}

// The lips give the windowed cost nothing (uniform grey on a plane), so they
// must not be confident; relaxation gives them the flow of the patch's
// boundary. That is a membrane, which has no maximum inside, but the truth
// peaks in the patch (the jaw's motion is centred on the lips): its
// Laplacian there is 2 * 12 / 45^2 = 0.012 cells per cell^2, so over the
// patch's half-height a = 12 cells the membrane falls short by up to
// 0.012 * a^2 / 2 = 0.85 cells, and by about half that typically.
TEST(OpticalFlow, RelaxationCarriesFlowIntoTheLowContrastPatch) {
  const Pair& p = Jaw();
  const FlowResult r = RunFlow(p, nullptr);
  cv::Mat1b lips(kRows, kCols, uint8_t{0});
  lips(cv::Rect(kLips.x + 3, kLips.y + 3, kLips.width - 6, kLips.height - 6)).setTo(255);
  const int confident = cv::countNonZero(r.confident & lips);
  const int cells = cv::countNonZero(lips);
  std::printf("lip patch: %d of %d cells confident\n", confident, cells);
  EXPECT_LT(confident, cells / 10);
  const Errors e = Measure(r.flow, p.truth, lips);
  Print("lip patch (relaxed)", e);
  double truth_mean = cv::mean(p.truth, lips)[1];
  std::printf("lip patch: true vertical motion %.2f cells\n", truth_mean);
  EXPECT_GT(truth_mean, 8);  // the patch does move
  EXPECT_LT(e.median, 0.6);
  EXPECT_LT(e.max, 0.85);
}

// A hole in the reference gets flow by relaxation only (the truth there is
// near zero, on the upper face); a hole in the frame, in the moving region,
// leaves the cells that would match into it to relaxation too. Neither may
// leave a non-finite flow or disturb the cells around it.
TEST(OpticalFlow, HolesInEitherImageDoNotBreakIt) {
  const Pair& p = Jaw();
  const FlowResult r = RunFlow(p, nullptr);
  ASSERT_TRUE(cv::checkRange(r.flow));
  cv::Mat1b ref_hole(kRows, kCols, uint8_t{0}), frame_hole(kRows, kCols, uint8_t{0});
  cv::Mat1b frame_hole_core(kRows, kCols, uint8_t{0});
  cv::circle(ref_hole, kRefHole, static_cast<int>(kHoleRadius) - 1, 255, cv::FILLED);
  for (int y = 0; y < kRows; ++y)
    for (int x = 0; x < kCols; ++x) {
      const double d = std::hypot(x + p.truth(y, x)[0] - kFrameHole.x, y + p.truth(y, x)[1] - kFrameHole.y);
      if (d < kHoleRadius - 1) frame_hole(y, x) = 255;
      // A cell whose own match is invalid may still be determined by the
      // rest of its window; one whose whole window matches into the hole
      // may not.
      if (d < kHoleRadius - 4) frame_hole_core(y, x) = 255;
    }
  EXPECT_EQ(cv::countNonZero(r.confident & ref_hole), 0);
  EXPECT_EQ(cv::countNonZero(r.confident & frame_hole_core), 0);
  const Errors in_ref = Measure(r.flow, p.truth, ref_hole);
  const Errors in_frame = Measure(r.flow, p.truth, frame_hole);
  Print("reference hole (relaxed)", in_ref);
  Print("cells matching the frame's hole (relaxed)", in_frame);
  // A 10-cell disk filled from its rim: the truth's curvature over 10 cells
  // gives 0.3 cells at most (as for the lips).
  EXPECT_LT(in_ref.max, 0.5);
  EXPECT_LT(in_frame.max, 1.0);
}

// Warm-started with the truth, the flow stays on it; warm-started with the
// previous frame's flow (here the truth of a jaw 80 % as far: up to 2.4
// cells of change, what 40 Hz gives at 50 mm/s), it reaches this frame's.
TEST(OpticalFlow, WarmStartKeepsAndFollows) {
  const Pair& p = Jaw();
  const cv::Mat1b measurable = Measurable(p);
  const FlowResult kept = RunFlow(p, &p.truth);
  const Errors e_kept = Measure(kept.flow, p.truth, measurable);
  Print("warm start from the truth", e_kept);
  EXPECT_LT(e_kept.median, 0.1);
  EXPECT_LT(e_kept.p95, 0.25);
  const cv::Mat2f previous = Truth(0.8);
  const FlowResult followed = RunFlow(p, &previous);
  const Errors e_followed = Measure(followed.flow, p.truth, measurable);
  Print("warm start from the previous frame", e_followed);
  EXPECT_LT(e_followed.median, 0.1);
  EXPECT_LT(e_followed.p95, 0.25);
}

TEST(OpticalFlow, NamesBadInputs) {
  const Pair& p = Jaw();
  FlowResult r;
  FlowOptions options;
  const auto message = [&](const cv::Mat2f& ref, const cv::Mat1b& ref_valid, const cv::Mat2f& frame,
                           const cv::Mat1b& frame_valid, const cv::Mat2f* initial, const FlowOptions& o) {
    const Status s = ComputeFlow(ref, ref_valid, frame, frame_valid, initial, o, &r);
    EXPECT_FALSE(s.ok());
    return s.message();
  };
  const cv::Mat2f small(100, 100, cv::Vec2f(0, 0));
  EXPECT_NE(message(p.reference, p.reference_valid, small, p.frame_valid, nullptr, options).find("frame image"),
            std::string::npos);
  EXPECT_NE(message(cv::Mat2f(), p.reference_valid, p.frame, p.frame_valid, nullptr, options).find("reference"),
            std::string::npos);
  EXPECT_NE(message(p.reference, cv::Mat1b(10, 10), p.frame, p.frame_valid, nullptr, options)
                .find("reference validity mask"),
            std::string::npos);
  EXPECT_NE(message(p.reference, p.reference_valid, p.frame, cv::Mat1b(), nullptr, options)
                .find("frame validity mask"),
            std::string::npos);
  EXPECT_NE(message(p.reference, p.reference_valid, p.frame, p.frame_valid, &small, options).find("initial flow"),
            std::string::npos);
  const cv::Mat2f tiny(6, 6, cv::Vec2f(0, 0));
  const cv::Mat1b tiny_valid(6, 6, uint8_t{255});
  EXPECT_NE(message(tiny, tiny_valid, tiny, tiny_valid, nullptr, options).find("at least"), std::string::npos);
  // A CV_32FC2 type is the signature's; anything else converts or throws in
  // cv::Mat_ before the call. Options are named by field.
  const std::vector<std::pair<std::function<void(FlowOptions*)>, std::string>> bad = {
      {[](FlowOptions* o) { o->levels = 0; }, "levels"},
      {[](FlowOptions* o) { o->warm_levels = 9; }, "warm_levels"},
      {[](FlowOptions* o) { o->window_px = 4; }, "window_px"},
      {[](FlowOptions* o) { o->iterations = 0; }, "iterations"},
      {[](FlowOptions* o) { o->finest_iterations = 0; }, "finest_iterations"},
      {[](FlowOptions* o) { o->min_eigen = 0; }, "min_eigen"},
      {[](FlowOptions* o) { o->relax_iterations = -1; }, "relax_iterations"},
      {[](FlowOptions* o) { o->finest_relax_iterations = -1; }, "finest_relax_iterations"},
      {[](FlowOptions* o) { o->relax_low_weight = 1; }, "relax_low_weight"},
      {[](FlowOptions* o) { o->max_step_px = 0; }, "max_step_px"},
  };
  for (const auto& [spoil, field] : bad) {
    FlowOptions o;
    spoil(&o);
    std::string error;
    EXPECT_FALSE(o.IsValid(&error)) << field;
    EXPECT_NE(error.find(field), std::string::npos) << error;
    EXPECT_NE(message(p.reference, p.reference_valid, p.frame, p.frame_valid, nullptr, o).find(field),
              std::string::npos);
  }
  std::string error;
  EXPECT_TRUE(FlowOptions().IsValid(&error)) << error;
}

}  // namespace
}  // namespace articula::reg
