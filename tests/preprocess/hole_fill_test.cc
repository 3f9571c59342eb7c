// Hole filling: gaps inside a row of an analytic sphere are filled on the
// pixel rays and follow the curve (a tenth of the chord's error or better),
// measured pixels untouched and the filled ones flagged; the polynomial
// takes the kink out where a chord would meet the measured surface; a mouth
// whose lips slope back becomes concave behind them; gaps that are no holes
// (touching the image edge, too long, a step between two surfaces, outside
// the region) stay; bad options are named.
#include "pipeline/preprocess/hole_fill.h"

#include <cmath>
#include <cstring>

#include <gtest/gtest.h>

namespace articula::preprocess {
namespace {

const cv::Matx33d kK(1200, 0, 320, 0, 1200, 240, 0, 0, 1);
constexpr double kRadius = 80;  // mm, centre 560 mm ahead: the front at 480 mm, like a face
const cv::Vec3d kCentre(0, 0, 560);

// The sphere on the pixel rays, and a wall at 700 mm right of column 560.
DepthField Sphere() {
  DepthField d;
  d.points_mm = cv::Mat3f(480, 640, cv::Vec3f(NAN, NAN, NAN));
  d.valid = cv::Mat1b(480, 640, uint8_t{0});
  d.texture = cv::Mat1b(480, 640, uint8_t{0});
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) {
      const cv::Vec3d ray((u - 320) / 1200.0, (v - 240) / 1200.0, 1);
      const double b = ray.dot(kCentre), a = ray.dot(ray), c = kCentre.dot(kCentre) - kRadius * kRadius;
      const double disc = b * b - a * c;
      double s = 0;
      if (disc > 0) {
        s = (b - std::sqrt(disc)) / a;
      } else if (u >= 560) {
        s = 700;
      } else {
        continue;
      }
      const cv::Vec3d p = s * ray;
      d.points_mm(v, u) = cv::Vec3f(static_cast<float>(p[0]), static_cast<float>(p[1]), static_cast<float>(p[2]));
      d.valid(v, u) = 255;
      d.texture(v, u) = static_cast<uint8_t>(100 + u % 50);
    }
  return d;
}

// A deep copy (DepthField's mats share their data when copied).
DepthField Clone(const DepthField& d) {
  DepthField c;
  c.points_mm = d.points_mm.clone();
  c.valid = d.valid.clone();
  c.texture = d.texture.clone();
  return c;
}

void Cut(DepthField* d, cv::Rect r, cv::Mat1b* holes) {
  for (int v = r.y; v < r.y + r.height; ++v)
    for (int u = r.x; u < r.x + r.width; ++u) {
      ASSERT_TRUE(d->valid(v, u)) << u << "," << v;
      d->valid(v, u) = 0;
      d->points_mm(v, u) = cv::Vec3f(NAN, NAN, NAN);
      (*holes)(v, u) = 255;
    }
}

// How far the true surface leaves the straight chord (in z over the
// pixels) across the gap [u0, u1) of row v: the linear fill's own error.
double ChordError(const DepthField& truth, int v, int u0, int u1) {
  const double z0 = truth.points_mm(v, u0 - 1)[2], z1 = truth.points_mm(v, u1)[2];
  double worst = 0;
  for (int u = u0; u < u1; ++u) {
    const double a = static_cast<double>(u - u0 + 1) / (u1 - u0 + 1);
    worst = std::max(worst, std::abs(z0 + a * (z1 - z0) - truth.points_mm(v, u)[2]));
  }
  return worst;
}

TEST(HoleFill, FillsGapsInsideRowsOnTheRaysAndFollowsTheCurve) {
  const DepthField truth = Sphere();
  DepthField d = Clone(truth);
  cv::Mat1b holes(480, 640, uint8_t{0});
  Cut(&d, {308, 228, 24, 24}, &holes);  // a square dropout at the front
  Cut(&d, {290, 300, 60, 1}, &holes);   // a slit
  Cut(&d, {250, 180, 3, 3}, &holes);    // a few pixels
  HoleFillResult r;
  ASSERT_TRUE(FillHoles(kK, HoleFillOptions(), &d, &r));
  EXPECT_EQ(cv::countNonZero(r.filled != holes), 0);
  EXPECT_EQ(r.filled_pixels, 24 * 24 + 60 + 9);
  EXPECT_EQ(r.gaps, 24 + 1 + 3);
  EXPECT_EQ(r.smoothed, r.gaps);  // every gap has flanks for a polynomial
  double worst_square = 0, worst_slit = 0;
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) {
      if (!holes(v, u)) {
        // Measured pixels are untouched, bit for bit.
        const cv::Vec3f a = d.points_mm(v, u), b = truth.points_mm(v, u);
        if (truth.valid(v, u)) {
          ASSERT_EQ(std::memcmp(&a, &b, sizeof a), 0) << u << "," << v;
        }
        continue;
      }
      ASSERT_TRUE(d.valid(v, u));
      const cv::Vec3f p = d.points_mm(v, u);
      // On the pixel's ray.
      EXPECT_NEAR(p[0], p[2] * (u - 320) / 1200.0, 1e-3);
      EXPECT_NEAR(p[1], p[2] * (v - 240) / 1200.0, 1e-3);
      const double e = std::abs(p[2] - truth.points_mm(v, u)[2]);
      (v == 300 ? worst_slit : worst_square) = std::max(v == 300 ? worst_slit : worst_square, e);
    }
  // The sphere leaves a chord by 0.15 mm over the square's 24 px and 0.9 mm
  // over the slit's 60: that is the linear fill's error. The polynomials
  // through the flanks follow the curve instead: within a tenth of it.
  const double chord_square = ChordError(truth, 240, 308, 332), chord_slit = ChordError(truth, 300, 290, 350);
  std::printf("worst error: square %.4f mm (chord %.3f), slit %.4f mm (chord %.3f)\n", worst_square, chord_square,
              worst_slit, chord_slit);
  EXPECT_GT(chord_slit, 0.5);
  EXPECT_LE(worst_square, 0.1 * chord_square);
  EXPECT_LE(worst_slit, 0.1 * chord_slit);
}

// Where a straight chord meets the curved surface there is a kink; the
// polynomial continues the curve into the gap. Measured by the largest
// second difference of z along the row, over the gap and its ends.
TEST(HoleFill, PolynomialSmoothingTakesTheKinkOutAtTheEnds) {
  double kink[2];
  for (int smooth = 0; smooth < 2; ++smooth) {
    DepthField d = Sphere();
    cv::Mat1b holes(480, 640, uint8_t{0});
    Cut(&d, {250, 260, 80, 1}, &holes);
    HoleFillOptions o;
    if (!smooth) o.degrees.clear();
    HoleFillResult r;
    ASSERT_TRUE(FillHoles(kK, o, &d, &r));
    double worst = 0;
    for (int u = 245; u < 335; ++u)
      worst = std::max(worst, static_cast<double>(std::abs(d.points_mm(260, u + 1)[2] - 2 * d.points_mm(260, u)[2] +
                                                           d.points_mm(260, u - 1)[2])));
    kink[smooth] = worst;
  }
  std::printf("largest second difference along the row: %.4f mm linear, %.4f mm smoothed\n", kink[0], kink[1]);
  EXPECT_LT(kink[1], 0.2 * kink[0]);
}

// A mouth: the lips slope back into the hole between them (a V in z along
// the row, 8 mm deep over 3 mm each side). The chord across is flat; the
// polynomial follows the lips' slope back: a smooth concave surface behind
// them, deepest in the middle, never in front of the lip edges.
TEST(HoleFill, AFilledMouthIsConcaveBehindTheLips) {
  DepthField d;
  d.points_mm = cv::Mat3f(20, 200, cv::Vec3f(NAN, NAN, NAN));
  d.valid = cv::Mat1b(20, 200, uint8_t{255});
  const int u0 = 70, u1 = 130;  // the hole
  for (int v = 0; v < 20; ++v)
    for (int u = 0; u < 200; ++u) {
      // Lips: z rises 0.25 mm per pixel toward the hole (about 35 degrees).
      const double z = 480 + (u < u0 ? 0.25 * std::max(0, u - (u0 - 12)) : 0.25 * std::max(0, (u1 + 11) - u));
      d.points_mm(v, u) = cv::Vec3f(static_cast<float>(z * (u - 320) / 1200.0), static_cast<float>(z * (v - 240) / 1200.0),
                                    static_cast<float>(z));
      if (u >= u0 && u < u1) d.valid(v, u) = 0;
    }
  HoleFillResult r;
  ASSERT_TRUE(FillHoles(kK, HoleFillOptions(), &d, &r));
  ASSERT_EQ(r.gaps, 20);
  EXPECT_EQ(r.smoothed, 20);
  const double edge = d.points_mm(10, u0 - 1)[2];  // 483 mm
  double deepest = 0;
  for (int u = u0; u < u1; ++u) {
    const double z = d.points_mm(10, u)[2];
    EXPECT_GE(z, edge - 1e-3) << u;  // behind the lip edges
    deepest = std::max(deepest, z - edge);
    if (u > u0 && u + 1 < u1) {  // concave seen from the camera: z'' <= 0 along the row
      const double z2 = d.points_mm(10, u + 1)[2] - 2 * z + d.points_mm(10, u - 1)[2];
      EXPECT_LE(z2, 1e-4) << u;
    }
  }
  const double middle = d.points_mm(10, 100)[2] - edge;
  std::printf("filled mouth: %.2f mm behind the lip edges in the middle, %.2f mm at the deepest\n", middle, deepest);
  EXPECT_GT(middle, 2.0);  // the chord would give 0
  EXPECT_NEAR(middle, deepest, 0.2);
}

TEST(HoleFill, LeavesGapsThatAreNoHoles) {
  DepthField d = Sphere();
  cv::Mat1b holes(480, 640, uint8_t{0});
  Cut(&d, {250, 200, 130, 1}, &holes);  // longer than max_gap_px (120)
  const DepthField before = Clone(d);
  HoleFillResult r;
  ASSERT_TRUE(FillHoles(kK, HoleFillOptions(), &d, &r));
  // The background left and right of the sphere touches the image edge or
  // ends on the wall 140+ mm behind it: none of it is filled; nor the slit.
  EXPECT_EQ(r.filled_pixels, 0);
  EXPECT_EQ(cv::countNonZero(d.valid != before.valid), 0);

  // Inside a region that excludes part of a gap, that gap stays.
  DepthField e = Sphere();
  cv::Mat1b holes2(480, 640, uint8_t{0});
  Cut(&e, {300, 240, 20, 1}, &holes2);
  Cut(&e, {300, 250, 20, 1}, &holes2);
  cv::Mat1b region(480, 640, uint8_t{255});
  region(250, 310) = 0;
  ASSERT_TRUE(FillHoles(kK, HoleFillOptions(), &e, &r, region));
  EXPECT_EQ(r.gaps, 1);
  EXPECT_TRUE(e.valid(240, 310));
  EXPECT_FALSE(e.valid(250, 310));
}

TEST(HoleFill, BadOptionsAndInputsAreNamed) {
  DepthField d = Sphere();
  HoleFillResult r;
  HoleFillOptions o;
  o.degrees = {25};
  Status s = FillHoles(kK, o, &d, &r);  // more terms than two 12-pixel flanks determine
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("degree"), std::string::npos) << s.message();
  o = HoleFillOptions();
  o.max_gap_px = 0;
  s = FillHoles(kK, o, &d, &r);
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("max_gap_px"), std::string::npos) << s.message();
  s = FillHoles(kK, HoleFillOptions(), &d, &r, cv::Mat1b(10, 10, uint8_t{255}));
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("region is 10x10"), std::string::npos) << s.message();
}

}  // namespace
}  // namespace articula::preprocess
