// Rigid alignment from markers: an exact pose is recovered exactly; with
// marker noise of 0.05 mm the pose is within the required 0.2 degrees and
// 0.3 mm over many random poses; markers that do not move with the head
// are rejected and the pose stays accurate; too few agreeing markers give
// an error naming the counts.
#include "pipeline/register/rigid_align.h"

#include <random>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

namespace articula::reg {
namespace {

// Markers where a face has its rigid ones (mm, head frame, the face 500 mm
// ahead): forehead, nose bridge and tip, around the eyes.
std::vector<Eigen::Vector3d> FaceMarkers() {
  return {{-30, -55, 505}, {0, -60, 500}, {30, -55, 505}, {0, -25, 490}, {0, 5, 475},
          {-45, -25, 510}, {-20, -28, 500}, {20, -28, 500}, {45, -25, 510}};
}

RigidPose RandomPose(std::mt19937* rng, double max_deg, double max_mm) {
  std::uniform_real_distribution<double> u(-1, 1);
  const Eigen::Vector3d axis = Eigen::Vector3d(u(*rng), u(*rng), u(*rng)).normalized();
  RigidPose p;
  // Rotation about the head's centre (120 mm behind the face's front).
  const Eigen::Vector3d centre(0, 0, 600);
  p.rotation = Eigen::AngleAxisd(max_deg * u(*rng) * M_PI / 180, axis).toRotationMatrix();
  p.translation = centre - p.rotation * centre + max_mm * Eigen::Vector3d(u(*rng), u(*rng), u(*rng));
  return p;
}

std::vector<Eigen::Vector3d> Moved(const std::vector<Eigen::Vector3d>& ref, const RigidPose& p) {
  std::vector<Eigen::Vector3d> out;
  for (const auto& x : ref) out.push_back(p.rotation * x + p.translation);
  return out;
}

TEST(RigidAlign, RecoversAnExactPose) {
  std::mt19937 rng(1);
  const auto ref = FaceMarkers();
  for (int k = 0; k < 20; ++k) {
    const RigidPose truth = RandomPose(&rng, 15, 30);
    auto r = AlignRigid(ref, Moved(ref, truth), nullptr, RigidAlignOptions());
    ASSERT_TRUE(r) << r.message();
    EXPECT_LT(RotationAngleDeg(r->frame_from_reference.rotation, truth.rotation), 1e-6);
    EXPECT_LT((r->frame_from_reference.translation - truth.translation).norm(), 1e-6);
    EXPECT_EQ(r->inliers, 9);
    EXPECT_LT(r->rms_mm, 1e-9);
  }
}

// Marker positions from the depth field: about 0.1 px of tracking at 0.4
// mm per px and 0.05 mm of depth noise: 0.05 mm per coordinate. Over 500
// random poses the worst error stays within the required bounds.
TEST(RigidAlign, WithMarkerNoiseThePoseIsWithinTheRequiredBounds) {
  std::mt19937 rng(2);
  std::normal_distribution<double> noise(0, 0.05);
  const auto ref = FaceMarkers();
  double worst_deg = 0, worst_mm = 0;
  for (int k = 0; k < 500; ++k) {
    const RigidPose truth = RandomPose(&rng, 10, 20);
    auto seen = Moved(ref, truth);
    for (auto& x : seen) x += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    auto r = AlignRigid(ref, seen, nullptr, RigidAlignOptions());
    ASSERT_TRUE(r) << r.message();
    EXPECT_EQ(r->inliers, 9);  // 0.05 mm of noise is no outlier
    worst_deg = std::max(worst_deg, RotationAngleDeg(r->frame_from_reference.rotation, truth.rotation));
    // The translation is judged where it matters: at the face (the markers' centre).
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const auto& x : ref) c += x / static_cast<double>(ref.size());
    worst_mm = std::max(worst_mm, ((r->frame_from_reference.rotation * c + r->frame_from_reference.translation) - (truth.rotation * c + truth.translation)).norm());
  }
  std::printf("worst over 500 poses: %.3f degrees, %.3f mm at the face\n", worst_deg, worst_mm);
  EXPECT_LE(worst_deg, 0.2);
  EXPECT_LE(worst_mm, 0.3);
}

TEST(RigidAlign, MarkersThatDoNotMoveWithTheHeadAreRejected) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 0.05);
  const auto ref = FaceMarkers();
  const RigidPose truth = RandomPose(&rng, 10, 20);
  auto seen = Moved(ref, truth);
  for (auto& x : seen) x += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
  seen[0] += Eigen::Vector3d(0, -4, 1);  // an eyebrow raised
  seen[6] += Eigen::Vector3d(2, 2, 0);   // a marker the tracker mistook
  auto r = AlignRigid(ref, seen, nullptr, RigidAlignOptions());
  ASSERT_TRUE(r) << r.message();
  EXPECT_FALSE(r->inlier[0]);
  EXPECT_FALSE(r->inlier[6]);
  EXPECT_EQ(r->inliers, 7);
  EXPECT_LT(RotationAngleDeg(r->frame_from_reference.rotation, truth.rotation), 0.2);
  EXPECT_LT(r->rms_mm, 0.15);

  // A marker the tracker reported lost is not used at all.
  std::vector<bool> usable(ref.size(), true);
  usable[3] = false;
  seen[3] += Eigen::Vector3d(50, 50, 50);
  r = AlignRigid(ref, seen, &usable, RigidAlignOptions());
  ASSERT_TRUE(r) << r.message();
  EXPECT_FALSE(r->inlier[3]);
  EXPECT_LT(RotationAngleDeg(r->frame_from_reference.rotation, truth.rotation), 0.2);
}

TEST(RigidAlign, TooFewAgreeingMarkersIsAnErrorNamingTheCounts) {
  const auto ref = FaceMarkers();
  std::vector<Eigen::Vector3d> scattered = ref;
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-10, 10);
  for (auto& x : scattered) x += Eigen::Vector3d(u(rng), u(rng), u(rng));
  auto r = AlignRigid(ref, scattered, nullptr, RigidAlignOptions());
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("of 9 usable markers"), std::string::npos) << r.message();
  EXPECT_NE(r.message().find("at least 4 are needed"), std::string::npos) << r.message();

  auto mismatch = AlignRigid(ref, std::vector<Eigen::Vector3d>(3), nullptr, RigidAlignOptions());
  ASSERT_FALSE(mismatch);
  EXPECT_NE(mismatch.message().find("9 reference markers but 3 frame markers"), std::string::npos);

  RigidAlignOptions bad;
  bad.min_markers = 2;
  auto refused = AlignRigid(ref, ref, nullptr, bad);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.message().find("min_markers"), std::string::npos);
}

}  // namespace
}  // namespace articula::reg
