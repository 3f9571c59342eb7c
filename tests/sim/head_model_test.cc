// The parametric head: human proportions, a mouth that follows the
// articulation, blinking eyes, markers on the skin, exact correspondence.
#include <cmath>

#include <gtest/gtest.h>

#include "pipeline/sim/head_model.h"

namespace articula::sim {
namespace {

HeadPose Open(double jaw, double closure = 0, double round = 0) {
  HeadPose p;
  p.articulation.jaw_open_mm = jaw;
  p.articulation.lip_closure = closure;
  p.articulation.lip_round = round;
  return p;
}

TEST(HeadModel, HumanProportions) {
  const HeadModel head;
  const HeadPose rest;
  // Face width at cheek level: the surface spans about 140 mm.
  double left = 0, right = 0;
  for (double x = -90; x <= 90; x += 0.25)
    if (head.At(x, 0, rest).hit) {
      left = std::min(left, x);
      right = std::max(right, x);
    }
  EXPECT_NEAR(right - left, 140.0 * std::sqrt(0.97), 1.0);
  // The nose tip is the point nearest the camera, about 20 mm in front of the cheeks.
  const double tip = head.At(0, 15, rest).z_mm, cheek = head.At(40, 15, rest).z_mm;
  for (double y = -60; y <= 90; y += 2) EXPECT_GE(head.At(0, y, rest).z_mm, tip - 1e-9) << y;
  EXPECT_GT(cheek - tip, 15.0);
  EXPECT_NEAR(head.Mouth(rest).width_mm, 50.0, 1e-9);
}

TEST(HeadModel, MouthOpensByTheLipAperture) {
  const HeadModel head;
  for (double jaw : {0.0, 5.0, 12.0, 20.0}) {
    const HeadPose pose = Open(jaw);
    const double expected = pose.articulation.LipApertureMm();
    // Scan down the midline: the gap between the lips is inner-mouth material.
    double first = 1e9, last = -1e9;
    bool teeth = false;
    for (double y = 30; y < 80; y += 0.05) {
      const SurfacePoint s = head.At(0, y, pose);
      const bool inside = s.material == Material::kTeeth || s.material == Material::kTongue || s.material == Material::kCavity;
      teeth |= s.material == Material::kTeeth;
      if (inside) {
        first = std::min(first, y);
        last = std::max(last, y);
      }
    }
    if (expected == 0) {
      EXPECT_EQ(first, 1e9) << "a closed mouth shows no inner mouth";
    } else {
      EXPECT_NEAR(last - first, expected, 0.1) << "jaw " << jaw;
      EXPECT_TRUE(teeth) << "teeth visible with the jaw " << jaw << " mm open";
    }
  }
  // Lips pressed together (p b m): closed whatever the jaw.
  EXPECT_EQ(head.Mouth(Open(10, 1.0)).aperture_mm(), 0.0);
  // Rounding narrows the mouth by a quarter and protrudes the lips.
  EXPECT_NEAR(head.Mouth(Open(5, 0, 1.0)).width_mm, 37.5, 1e-9);
  EXPECT_LT(head.At(0, 44, Open(5, 0, 1.0)).z_mm, head.At(0, 44, Open(5)).z_mm - 3.0);
}

TEST(HeadModel, CorrespondenceIsExact) {
  // A skin point found at a spatial position maps back to that position.
  const HeadModel head;
  const HeadPose pose = Open(15, 0, 0.4);
  int checked = 0;
  for (double y = -80; y <= 90; y += 3.7)
    for (double x = -60; x <= 60; x += 4.1) {
      const SurfacePoint s = head.At(x, y, pose);
      if (!s.hit || (s.material != Material::kSkin && s.material != Material::kLip && s.material != Material::kMarker))
        continue;
      const cv::Vec3d back = head.SkinToHead(s.material_xy, pose);
      ASSERT_NEAR(back[0], x, 0.01) << x << "," << y;
      ASSERT_NEAR(back[1], y, 0.01) << x << "," << y;
      ASSERT_NEAR(back[2], s.z_mm, 0.01) << x << "," << y;
      ++checked;
    }
  EXPECT_GT(checked, 800);
}

TEST(HeadModel, MarkersSitOnSkinAndMoveWithIt) {
  const HeadModel head;
  EXPECT_GE(head.markers().size(), 45u);
  EXPECT_LE(head.markers().size(), 55u);
  const HeadPose rest, open = Open(18);
  for (const cv::Vec2d& m : head.markers()) {
    const SurfacePoint s = head.At(m[0], m[1], rest);
    EXPECT_EQ(s.material, Material::kMarker) << m;
  }
  // The marker on the chin drops with the jaw (0.9 of the jaw opening), the
  // forehead ones stay.
  const cv::Vec3d chin = head.SkinToHead({0, 80}, open), brow = head.SkinToHead({0, -75}, open);
  EXPECT_GT(chin[1] - 80, 0.9 * 18 * 0.8);
  EXPECT_NEAR(brow[1], -75, 1e-6);
  const cv::Vec3d moved = head.SkinToHead({0, 80}, open);
  EXPECT_EQ(head.At(moved[0], moved[1], open).material, Material::kMarker);
}

TEST(HeadModel, EyesBlink) {
  const HeadModel head;
  HeadPose p;
  EXPECT_EQ(head.At(32, -20, p).material, Material::kIris);
  EXPECT_EQ(head.At(40, -20, p).material, Material::kEye);
  p.blink = 1;
  EXPECT_EQ(head.At(32, -20, p).material, Material::kSkin);
  EXPECT_EQ(head.At(40, -20, p).material, Material::kSkin);
}

}  // namespace
}  // namespace articula::sim
