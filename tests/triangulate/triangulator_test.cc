// Triangulation from exact columns: the ray-plane algebra, lens distortion
// handling, and the rejection rules (grazing rays, outside the projector).
#include <cmath>
#include <limits>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "pipeline/sim/analytic_scene.h"
#include "pipeline/sim/default_rig.h"
#include "pipeline/triangulate/triangulator.h"

namespace articula {
namespace {

// Projector column of a camera-frame point (pinhole, as the triangulator assumes).
double ColumnOf(const Calibration& c, const cv::Vec3d& p) {
  const cv::Vec3d q = c.proj_from_cam_rotation * p + c.proj_from_cam_translation_mm;
  return c.projector_matrix(0, 0) * q[0] / q[2] + c.projector_matrix(0, 1) * q[1] / q[2] + c.projector_matrix(0, 2);
}

// Exact columns for every pixel of the given grid (raw = through the lens).
codec::DecodedGroup ExactColumns(const Calibration& c, const sim::Scene& scene, bool through_lens) {
  const cv::Size size = c.camera_size;
  codec::DecodedGroup g;
  g.column.create(size);
  g.mask.create(size);
  g.texture = cv::Mat1b(size, uint8_t{128});
  g.quality = cv::Mat1f(size, 100.0f);
  std::vector<cv::Point2f> pix, norm;
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) pix.emplace_back(static_cast<float>(x), static_cast<float>(y));
  if (through_lens)
    cv::undistortPoints(pix, norm, c.camera_matrix, c.camera_distortion, cv::noArray(), cv::noArray(),
                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-12));
  const cv::Matx33d kinv = c.camera_matrix.inv();
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) {
      const size_t i = static_cast<size_t>(y) * size.width + x;
      const cv::Vec3d ray = through_lens ? cv::Vec3d(norm[i].x, norm[i].y, 1) : kinv * cv::Vec3d(x, y, 1);
      sim::Hit hit;
      const bool ok = scene.Intersect(cv::Vec3d(0, 0, 0), ray, 1e-9, 1e9, &hit);
      g.column(y, x) = ok ? static_cast<float>(ColumnOf(c, hit.point)) : std::numeric_limits<float>::quiet_NaN();
      g.mask(y, x) = ok ? 255 : 0;
    }
  return g;
}

cv::Vec3d PinholeTruth(const Calibration& c, const sim::Scene& scene, int x, int y) {
  sim::Hit hit;
  scene.Intersect(cv::Vec3d(0, 0, 0), c.camera_matrix.inv() * cv::Vec3d(x, y, 1), 1e-9, 1e9, &hit);
  return hit.point;
}

TEST(Triangulator, ExactColumnsGiveExactPoints) {
  const Calibration c = sim::DefaultRigCalibration();
  const sim::Scene scene = sim::SphereScene();
  auto tri = Triangulator::Create(c);
  ASSERT_TRUE(tri) << tri.message();
  DepthField depth;
  codec::DecodedGroup g = ExactColumns(c, scene, false);
  ASSERT_TRUE(tri->Triangulate(&g, &depth));
  double worst = 0;
  int n = 0;
  for (int y = 0; y < 480; y += 3)
    for (int x = 0; x < 640; x += 3) {
      if (!depth.valid(y, x)) continue;
      worst = std::max(worst, cv::norm(cv::Vec3d(depth.points_mm(y, x)) - PinholeTruth(c, scene, x, y)));
      ++n;
    }
  EXPECT_GT(n, 25000);
  // float32 arithmetic at 500-600 mm: a few ulps (6e-5 mm each) through one division.
  EXPECT_LT(worst, 0.005) << "mm";
}

TEST(Triangulator, LensDistortionIsUndone) {
  // Columns decoded on the raw grid of a lens with ~5 px of corner distortion.
  const Calibration c = sim::DistortedRigCalibration();
  const sim::Scene scene = sim::PlaneScene();
  auto tri = Triangulator::Create(c);
  ASSERT_TRUE(tri);
  DepthField depth;
  codec::DecodedGroup g = ExactColumns(c, scene, true);
  ASSERT_TRUE(tri->Triangulate(&g, &depth));
  double worst = 0;
  int n = 0;
  for (int y = 0; y < 480; y += 2)
    for (int x = 0; x < 640; x += 2) {
      if (!depth.valid(y, x)) continue;
      worst = std::max(worst, cv::norm(cv::Vec3d(depth.points_mm(y, x)) - PinholeTruth(c, scene, x, y)));
      ++n;
    }
  EXPECT_GT(n, 60000);
  // Bilinear resampling of a smooth column map plus OpenCV's fixed-point map
  // (1/32 px): about 1/32 px of column error at ~0.8 mm per column.
  EXPECT_LT(worst, 0.05) << "mm";

  // Ignoring the distortion would put corner points millimetres off.
  Calibration ignored = c;
  ignored.camera_distortion.assign(5, 0.0);
  auto naive = Triangulator::Create(ignored);
  ASSERT_TRUE(naive);
  DepthField wrong;
  g = ExactColumns(c, scene, true);
  ASSERT_TRUE(naive->Triangulate(&g, &wrong));
  ASSERT_TRUE(wrong.valid(10, 10));
  EXPECT_GT(cv::norm(cv::Vec3d(wrong.points_mm(10, 10)) - PinholeTruth(c, scene, 10, 10)), 1.0);
}

TEST(Triangulator, GrazingRaysAreRejected) {
  const Calibration c = sim::DefaultRigCalibration();
  const codec::DecodedGroup exact = ExactColumns(c, sim::PlaneScene(), false);
  const codec::DecodedGroup& g = exact;
  // The angle between the centre pixel's ray and its column plane.
  const int x = 320, y = 240;
  const double u = g.column(y, x);
  const cv::Vec3d n(c.projector_matrix(0, 0), c.projector_matrix(0, 1), c.projector_matrix(0, 2) - u);
  const cv::Vec3d d = c.camera_matrix.inv() * cv::Vec3d(x, y, 1);
  const double angle = std::asin(std::abs(n.dot(c.proj_from_cam_rotation * d)) / (cv::norm(n) * cv::norm(d))) * 180 / CV_PI;
  ASSERT_GT(angle, 10.0);  // a 150 mm baseline at 500 mm: about 17 degrees
  for (double delta : {-0.5, 0.5}) {
    Triangulator::Options o;
    o.min_ray_plane_angle_deg = angle + delta;
    auto tri = Triangulator::Create(c, o);
    ASSERT_TRUE(tri);
    DepthField depth;
    codec::DecodedGroup copy = ExactColumns(c, sim::PlaneScene(), false);
    ASSERT_TRUE(tri->Triangulate(&copy, &depth));
    EXPECT_EQ(depth.valid(y, x) != 0, delta < 0) << "threshold " << o.min_ray_plane_angle_deg << " deg";
  }
}

TEST(Triangulator, OutsideTheProjectorIsInvalid) {
  const Calibration c = sim::DefaultRigCalibration();
  codec::DecodedGroup g = ExactColumns(c, sim::PlaneScene(), false);
  auto tri = Triangulator::Create(c);
  ASSERT_TRUE(tri);
  DepthField depth;
  ASSERT_TRUE(tri->Triangulate(&g, &depth));
  ASSERT_TRUE(depth.valid(240, 320));
  g = ExactColumns(c, sim::PlaneScene(), false);
  g.column(240, 320) = -1.0f;
  g.column(240, 321) = c.projector_size.width + 0.0f;
  ASSERT_TRUE(tri->Triangulate(&g, &depth));
  EXPECT_FALSE(depth.valid(240, 320));
  EXPECT_FALSE(depth.valid(240, 321));
  EXPECT_TRUE(std::isnan(depth.points_mm(240, 320)[2]));

  // A projector whose rows all fall outside its image (principal point moved
  // far below): every point would be lit from outside the projector.
  Calibration off = c;
  off.projector_matrix(1, 2) += 3000;
  auto tri_off = Triangulator::Create(off);
  ASSERT_TRUE(tri_off);
  g = ExactColumns(off, sim::PlaneScene(), false);
  ASSERT_TRUE(tri_off->Triangulate(&g, &depth));
  EXPECT_EQ(depth.CountValid(), 0);
}

TEST(Triangulator, RejectsMismatchedSizeAndBadOptions) {
  const Calibration c = sim::DefaultRigCalibration();
  auto tri = Triangulator::Create(c);
  ASSERT_TRUE(tri);
  codec::DecodedGroup g;
  g.column = cv::Mat1f(100, 100, 0.0f);
  g.mask = cv::Mat1b(100, 100, uint8_t{0});
  g.texture = g.mask;
  g.quality = g.column;
  DepthField depth;
  const Status s = tri->Triangulate(&g, &depth);
  EXPECT_FALSE(s);
  EXPECT_NE(s.message().find("640x480"), std::string::npos) << s.message();
  Triangulator::Options o;
  o.min_ray_plane_angle_deg = 95;
  EXPECT_FALSE(Triangulator::Create(c, o));
}

}  // namespace
}  // namespace articula
