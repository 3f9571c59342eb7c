// The cylinder map: a textured sphere seen by a pinhole camera, mapped onto
// the grid, has the radius the geometry predicts at every cell; the same
// sphere moved rigidly and mapped back through the inverse b_from_a gives the
// same image. Linear interpolation over the depth grid's ~0.6 mm triangles
// departs from an 80 mm sphere by the sagitta l^2 / (8 R) < 0.001 mm, but
// the radius is interpolated linearly in (angle, height), not along the
// chord: toward the cap's rim, where the surface meets the radial rays at
// up to 60 degrees, the radius changes by ~1 mm per cell and that bends it
// by a few hundredths of a mm (measured 0.019). Radii agree to 0.03 mm,
// a fiftieth of the registration's error budget.
#include "pipeline/register/cylinder_map.h"

#include <cmath>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

namespace articula::reg {
namespace {

const cv::Matx33d kK(1000, 0, 320, 0, 1000, 240, 0, 0, 1);
constexpr double kRadius = 80;

// A sphere of kRadius at `centre`, with a texture fixed to it: rotated by
// `rotation` about its centre.
DepthField Sphere(const Eigen::Vector3d& centre, const Eigen::Matrix3d& rotation) {
  DepthField d;
  d.points_mm.create(480, 640);
  d.texture.create(480, 640);
  d.valid.create(480, 640);
  for (int y = 0; y < 480; ++y)
    for (int x = 0; x < 640; ++x) {
      const Eigen::Vector3d ray((x - kK(0, 2)) / kK(0, 0), (y - kK(1, 2)) / kK(1, 1), 1);
      // |s ray - c|^2 = R^2, the nearer root.
      const double a = ray.squaredNorm(), b = -2 * ray.dot(centre), c = centre.squaredNorm() - kRadius * kRadius;
      const double disc = b * b - 4 * a * c;
      d.valid(y, x) = 0;
      d.texture(y, x) = 0;
      d.points_mm(y, x) = cv::Vec3f(NAN, NAN, NAN);
      if (disc <= 0) continue;
      const Eigen::Vector3d p = ((-b - std::sqrt(disc)) / (2 * a)) * ray;
      const Eigen::Vector3d local = rotation.transpose() * (p - centre);
      if (local.z() > -30) continue;  // only the cap facing the camera (a face's extent)
      d.valid(y, x) = 255;
      d.points_mm(y, x) = cv::Vec3f(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
      d.texture(y, x) = cv::saturate_cast<uint8_t>(128 + 60 * std::sin(0.3 * local.x()) * std::cos(0.3 * local.y()));
    }
  return d;
}

TEST(CylinderMap, RadiusMatchesTheGeometry) {
  const Eigen::Vector3d centre(5, -3, 600);
  const DepthField d = Sphere(centre, Eigen::Matrix3d::Identity());
  auto grid = MakeCylinderGrid(d, CylinderGridOptions());
  ASSERT_TRUE(grid) << grid.message();
  CylinderImage image;
  MapToCylinder(d, RigidPose(), *grid, CylinderMapOptions(), &image);
  int checked = 0;
  double worst = 0;
  for (int r = 0; r < grid->rows; ++r)
    for (int c = 0; c < grid->cols; ++c) {
      if (!image.valid(r, c)) continue;
      // The radial ray from the axis at this cell meets the sphere at the
      // larger root of |o + s u - centre| = R.
      const Eigen::Vector3d o = grid->PointAt(c, r, 0), u = grid->PointAt(c, r, 1) - o;
      const double b = 2 * u.dot(o - centre), cc = (o - centre).squaredNorm() - kRadius * kRadius;
      const double s = (-b + std::sqrt(b * b - 4 * cc)) / 2;
      worst = std::max(worst, std::abs(s - image.radius(r, c)));
      ++checked;
    }
  std::printf("%d cells, worst radius error %.5f mm\n", checked, worst);
  EXPECT_GT(checked, 20000);  // the cap is ~110 mm across: ~40,000 cells of 0.5 mm
  EXPECT_LT(worst, 0.03);
  // A cell maps back to itself.
  double radius = 0;
  const cv::Point2d cell = grid->CellOf(grid->PointAt(100.25, 80.5, 77), &radius);
  EXPECT_NEAR(cell.x, 100.25, 1e-9);
  EXPECT_NEAR(cell.y, 80.5, 1e-9);
  EXPECT_NEAR(radius, 77, 1e-9);
}

TEST(CylinderMap, ARigidlyMovedSurfaceMapsBackToTheSameImage) {
  const Eigen::Vector3d centre(0, 0, 600);
  const DepthField a = Sphere(centre, Eigen::Matrix3d::Identity());
  auto grid = MakeCylinderGrid(a, CylinderGridOptions());
  ASSERT_TRUE(grid) << grid.message();
  CylinderImage ia, ib;
  MapToCylinder(a, RigidPose(), *grid, CylinderMapOptions(), &ia);
  // frame = R * reference + t: rotate 3 degrees about the sphere's centre, then move 4 mm.
  RigidPose b_from_a;
  b_from_a.rotation = Eigen::AngleAxisd(3 * M_PI / 180, Eigen::Vector3d(0.3, 1, 0.2).normalized()).toRotationMatrix();
  b_from_a.translation = centre - b_from_a.rotation * centre + Eigen::Vector3d(4, -2, 3);
  const DepthField b = Sphere(b_from_a.rotation * centre + b_from_a.translation, b_from_a.rotation);
  const RigidPose a_from_b = Inverse(b_from_a);
  MapToCylinder(b, a_from_b, *grid, CylinderMapOptions(), &ib);
  int both = 0;
  double worst_r = 0, worst_g = 0;
  for (int r = 0; r < grid->rows; ++r)
    for (int c = 0; c < grid->cols; ++c) {
      if (!ia.valid(r, c) || !ib.valid(r, c)) continue;
      ++both;
      worst_r = std::max(worst_r, static_cast<double>(std::abs(ia.radius(r, c) - ib.radius(r, c))));
      worst_g = std::max(worst_g, static_cast<double>(std::abs(ia.grey(r, c) - ib.grey(r, c))));
    }
  std::printf("%d cells in both, worst radius difference %.5f mm, grey %.3f\n", both, worst_r, worst_g);
  EXPECT_GT(both, 20000);
  EXPECT_LT(worst_r, 0.03);
  // The texture is quantised to whole grey levels where rendered, then
  // interpolated: two maps differ by at most one level plus interpolation.
  EXPECT_LT(worst_g, 1.5);
  double radius = 0, grey = 0;
  EXPECT_FALSE(SampleCylinder(ia, -1, 5, &radius, &grey));
  EXPECT_FALSE(SampleCylinder(ia, 0, 0, &radius, &grey));  // the margin: no surface
}

// Bilinear sampling needs only the cells it weighs: on a cell itself that
// cell, on its column the two above and below, else all four.
TEST(CylinderMap, SamplingNeedsOnlyTheCellsWithWeight) {
  CylinderImage im;
  im.radius = cv::Mat1f(3, 3, 100.f);
  im.grey = cv::Mat1f(3, 3, 50.f);
  im.valid = cv::Mat1b(3, 3, uint8_t{0});
  im.valid(1, 1) = im.valid(2, 1) = 255;  // the last row's (2, 2) is the grid's corner, not valid
  im.radius(1, 1) = 101.5f, im.grey(1, 1) = 70.f;
  im.radius(2, 1) = 103.5f;
  double radius = 0, grey = 0;
  ASSERT_TRUE(SampleCylinder(im, 1, 1, &radius, &grey));
  EXPECT_EQ(radius, 101.5);
  EXPECT_EQ(grey, 70.0);
  ASSERT_TRUE(SampleCylinder(im, 1, 1.5, &radius, &grey));  // down the column
  EXPECT_DOUBLE_EQ(radius, 102.5);
  EXPECT_FALSE(SampleCylinder(im, 1.25, 1, &radius, &grey));  // (1, 2) has weight, not valid
  EXPECT_FALSE(SampleCylinder(im, 1, 2.5, &radius, &grey));   // below the grid
  im.valid(2, 2) = 255;
  ASSERT_TRUE(SampleCylinder(im, 2, 2, &radius, &grey));  // the grid's last cell, on itself
  EXPECT_EQ(radius, 100.0);
}

TEST(CylinderMap, TooLittleSurfaceIsAnError) {
  DepthField d = Sphere({0, 0, 600}, Eigen::Matrix3d::Identity());
  d.valid.setTo(0);
  auto grid = MakeCylinderGrid(d, CylinderGridOptions());
  ASSERT_FALSE(grid);
  EXPECT_NE(grid.message().find("valid pixels"), std::string::npos) << grid.message();
  CylinderGridOptions bad;
  bad.cell_mm = 0;
  EXPECT_NE(MakeCylinderGrid(Sphere({0, 0, 600}, Eigen::Matrix3d::Identity()), bad).message().find("cell_mm"),
            std::string::npos);
}

}  // namespace
}  // namespace articula::reg
