// Per-phone clusters (pipeline/model/phone_clusters.h): counts, means,
// covariances and durations; a closure's core is its closed frame, so its
// core is closed where its plain mean (release included) is open; other
// phones' cores are their middle thirds.
#include "pipeline/model/phone_clusters.h"

#include <gtest/gtest.h>

namespace articula::model {
namespace {

LabelledFrame Frame(const std::string& phone, int occurrence, double aperture_mm, float other = 0) {
  LabelledFrame f;
  f.coordinates = Eigen::Vector2f(static_cast<float>(aperture_mm), other);
  f.phone = phone;
  f.occurrence = occurrence;
  f.lip_aperture_mm = aperture_mm;
  return f;
}

TEST(PhoneClusters, AClosuresCoreIsClosedWhereItsMeanIsOpen) {
  // Two /m/: closing, closed, opening (the release) over 5 and 3 frames;
  // one /aa/ over 6 frames.
  std::vector<LabelledFrame> frames;
  for (double a : {6.0, 2.0, 0.3, 4.0, 8.0}) frames.push_back(Frame("M", 0, a));
  for (int k = 0; k < 6; ++k) frames.push_back(Frame("aa", 1, 10.0 + k, static_cast<float>(k)));
  for (double a : {3.0, 0.5, 7.0}) frames.push_back(Frame("M", 2, a));
  auto clusters = ClusterByPhone(frames);
  ASSERT_TRUE(clusters) << clusters.message();
  ASSERT_EQ(clusters->size(), 2u);
  const PhoneCluster& m = (*clusters)[0];
  EXPECT_EQ(m.phone, "M");
  EXPECT_EQ(m.frames, 8);
  EXPECT_EQ(m.occurrences, 2);
  EXPECT_EQ(m.core_frames, 2);  // one per occurrence
  EXPECT_NEAR(m.aperture_mean_mm, (6 + 2 + 0.3 + 4 + 8 + 3 + 0.5 + 7) / 8.0, 1e-9);  // 3.85 mm: open
  EXPECT_NEAR(m.core_aperture_mean_mm, (0.3 + 0.5) / 2, 1e-9);                         // 0.4 mm: closed
  EXPECT_NEAR(m.core_mean[0], 0.4, 1e-6);
  EXPECT_NEAR(m.mean[0], 3.85, 1e-6);
  EXPECT_NEAR(m.duration_mean_s, (5 + 3) * 0.025 / 2, 1e-12);
  EXPECT_NEAR(m.duration_min_s, 0.075, 1e-12);
  EXPECT_NEAR(m.duration_max_s, 0.125, 1e-12);
  EXPECT_NEAR(m.duration_sd_s, std::sqrt(2 * 0.025 * 0.025 / 1.0), 1e-12);  // 0.125 and 0.075 about 0.1
  // Covariance: the sample variance of the first coordinate; the second is 0.
  double var = 0;
  for (double a : {6.0, 2.0, 0.3, 4.0, 8.0, 3.0, 0.5, 7.0}) var += (a - 3.85) * (a - 3.85);
  EXPECT_NEAR(m.covariance(0, 0), var / 7, 1e-5);
  EXPECT_NEAR(m.covariance(1, 1), 0, 1e-12);

  const PhoneCluster& aa = (*clusters)[1];
  EXPECT_EQ(aa.frames, 6);
  EXPECT_EQ(aa.core_frames, 2);  // frames 2 and 3 of 0..5
  EXPECT_NEAR(aa.core_mean[1], 2.5, 1e-6);
  EXPECT_NEAR(aa.mean[1], 2.5, 1e-6);
  EXPECT_NEAR(aa.core_mean[0], 12.5, 1e-6);
}

TEST(PhoneClusters, AShortOccurrenceKeepsItsMiddleFrame) {
  const std::vector<LabelledFrame> frames = {Frame("iy", 0, 5), Frame("iy", 1, 6), Frame("iy", 1, 7)};
  auto clusters = ClusterByPhone(frames);
  ASSERT_TRUE(clusters) << clusters.message();
  const PhoneCluster& iy = (*clusters)[0];
  EXPECT_EQ(iy.core_frames, 1 + 2);  // one frame: itself; two frames: both (no third to trim)
  EXPECT_NEAR(iy.covariance(0, 0), 1.0, 1e-9);
}

TEST(PhoneClusters, BadFramesAreNamed) {
  std::vector<LabelledFrame> frames = {Frame("M", 0, 1), Frame("M", 0, 2)};
  frames[1].coordinates = Eigen::Vector3f::Zero();
  EXPECT_NE(ClusterByPhone(frames).message().find("frame 1 has 3 coordinates, the first has 2"), std::string::npos);
  frames[1] = Frame("", 0, 2);
  EXPECT_NE(ClusterByPhone(frames).message().find("frame 1 has no phone"), std::string::npos);
  EXPECT_TRUE(ClusterByPhone({}));
}

}  // namespace
}  // namespace articula::model
