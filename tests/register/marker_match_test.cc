// Markers matched across sessions on the virtual rig's marker layout: two
// sessions of one head, the second moved (up to 15 degrees, 40 mm), talking
// (jaw open), markers missing on both sides, eye whites and stray blobs
// detected as markers, 0.15 mm of noise on every coordinate. No marker is
// ever matched to the wrong one; the rigid markers seen in both sessions
// are all matched; the pose is as good as the noise allows. Constellations
// that do not match (a random cloud, too few markers, a symmetric ring)
// fail with an error naming the counts.
#include "pipeline/register/marker_match.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "pipeline/sim/head_model.h"

namespace articula::reg {
namespace {

constexpr double kNoiseMm = 0.15;

// A constellation as detected: points in camera coordinates and, for the
// test only, which head marker each is (-1: a spurious detection).
struct Seen {
  std::vector<Eigen::Vector3d> points;
  std::vector<int> marker;
};

Eigen::Vector3d Head(const sim::HeadModel& head, const cv::Vec2d& material, const sim::HeadPose& pose) {
  const cv::Vec3d p = head.SkinToHead(material, pose);
  return {p[0], p[1], p[2]};
}

// The head's markers seen from `cam_from_head`, less `dropped`, plus
// spurious detections at the material points `spurious`, in shuffled order.
Seen Observe(const sim::HeadModel& head, const sim::HeadPose& pose, const RigidPose& cam_from_head,
             const std::vector<int>& dropped, const std::vector<cv::Vec2d>& spurious, std::mt19937* rng) {
  std::normal_distribution<double> noise(0, kNoiseMm);
  auto camera = [&](const Eigen::Vector3d& in_head) {
    return Eigen::Vector3d(cam_from_head.rotation * in_head + cam_from_head.translation +
                           Eigen::Vector3d(noise(*rng), noise(*rng), noise(*rng)));
  };
  Seen s;
  for (int i = 0; i < static_cast<int>(head.markers().size()); ++i) {
    if (std::find(dropped.begin(), dropped.end(), i) != dropped.end()) continue;
    s.points.push_back(camera(Head(head, head.markers()[static_cast<size_t>(i)], pose)));
    s.marker.push_back(i);
  }
  for (const auto& x : spurious) {
    s.points.push_back(camera(Head(head, x, pose)));
    s.marker.push_back(-1);
  }
  std::vector<size_t> order(s.points.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::shuffle(order.begin(), order.end(), *rng);
  Seen shuffled;
  for (size_t i : order) {
    shuffled.points.push_back(s.points[i]);
    shuffled.marker.push_back(s.marker[i]);
  }
  return shuffled;
}

// The face 500 mm in front of the camera, turned by up to max_deg about the
// head's centre (100 mm behind the face's front plane) and shifted by up to
// max_mm on each axis.
RigidPose CamFromHead(std::mt19937* rng, double max_deg, double max_mm) {
  std::uniform_real_distribution<double> u(-1, 1);
  const Eigen::Vector3d axis = Eigen::Vector3d(u(*rng), u(*rng), u(*rng)).normalized();
  const Eigen::Vector3d centre(0, 0, 100), face(0, 0, 500);
  RigidPose p;
  p.rotation = Eigen::AngleAxisd(max_deg * u(*rng) * M_PI / 180, axis).toRotationMatrix();
  p.translation = face + centre - p.rotation * centre + max_mm * Eigen::Vector3d(u(*rng), u(*rng), u(*rng));
  return p;
}

// Spurious blobs on the face at least 3 mm (a marker's diameter: closer,
// the detector sees one blob) from every marker.
std::vector<cv::Vec2d> StrayBlobs(const sim::HeadModel& head, int count, std::mt19937* rng) {
  std::uniform_real_distribution<double> ux(-55, 55), uy(-80, 80);
  std::vector<cv::Vec2d> out;
  while (static_cast<int>(out.size()) < count) {
    const cv::Vec2d x(ux(*rng), uy(*rng));
    bool clear = (x[0] / 70) * (x[0] / 70) + (x[1] / 100) * (x[1] / 100) < 0.8;
    for (const auto& mk : head.markers()) clear = clear && cv::norm(mk - x) >= 3;
    if (clear) out.push_back(x);
  }
  return out;
}

std::vector<int> RandomDrops(int markers, int count, std::mt19937* rng) {
  std::vector<int> all(static_cast<size_t>(markers));
  for (int i = 0; i < markers; ++i) all[static_cast<size_t>(i)] = i;
  std::shuffle(all.begin(), all.end(), *rng);
  all.resize(static_cast<size_t>(count));
  return all;
}

struct Score {
  int wrong = 0;
  // A stray blob of one session paired with one of the other, both at the
  // same place on the face (within tolerance): the same feature, as far as
  // any matcher can tell; no marker is mislabelled.
  int blob_pairs = 0;
  int common = 0, common_rigid = 0;   // markers seen in both; of those, the ones speech did not move
  int matched_rigid = 0, matched_moved = 0;
  double rotation_deg = 0, face_mm = 0;
};

// Scores a match against the truth: frame = truth * reference. A marker
// counts as rigid when speech moved it less than 0.5 mm.
Score Judge(const sim::HeadModel& head, const sim::HeadPose& pose, const Seen& ref, const Seen& frame,
            const MarkerMatch& match, const RigidPose& truth) {
  Score s;
  const sim::HeadPose neutral;
  for (size_t i = 0; i < ref.points.size(); ++i) {
    const int k = match.frame_of_reference[i];
    const int id = ref.marker[i];
    const bool in_frame = id >= 0 && std::find(frame.marker.begin(), frame.marker.end(), id) != frame.marker.end();
    const bool rigid =
        id >= 0 && (Head(head, head.markers()[static_cast<size_t>(id)], pose) -
                    Head(head, head.markers()[static_cast<size_t>(id)], neutral)).norm() < 0.5;
    if (in_frame) {
      ++s.common;
      s.common_rigid += rigid;
    }
    if (k < 0) continue;
    if (id < 0 && frame.marker[static_cast<size_t>(k)] < 0) {
      ++s.blob_pairs;
      continue;
    }
    if (id < 0 || frame.marker[static_cast<size_t>(k)] != id) {
      ++s.wrong;
      continue;
    }
    (rigid ? s.matched_rigid : s.matched_moved)++;
  }
  s.rotation_deg = RotationAngleDeg(match.frame_from_reference.rotation, truth.rotation);
  // The translation is judged at the face (the reference markers' centre).
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& x : ref.points) c += x / static_cast<double>(ref.points.size());
  s.face_mm = ((match.frame_from_reference.rotation * c + match.frame_from_reference.translation) - (truth.rotation * c + truth.translation)).norm();
  return s;
}

RigidPose Relative(const RigidPose& cam2_from_head, const RigidPose& cam1_from_head) {
  RigidPose p;  // cam2_from_cam1
  p.rotation = cam2_from_head.rotation * cam1_from_head.rotation.transpose();
  p.translation = cam2_from_head.translation - p.rotation * cam1_from_head.translation;
  return p;
}

const sim::HeadModel& Model() {
  static const sim::HeadModel head;
  return head;
}

TEST(MarkerMatch, TwoSessionsOneTalkingEveryMatchIsRightAndTheRigidOnesAllFound) {
  const auto& head = Model();
  const int n = static_cast<int>(head.markers().size());
  std::mt19937 rng(7);
  const RigidPose cam1_from_head = CamFromHead(&rng, 3, 5);
  const RigidPose cam2_from_head = CamFromHead(&rng, 15, 40);
  sim::HeadPose talking;
  talking.articulation.jaw_open_mm = 8;
  // Shadowed in the reference: a forehead marker, a nose wing, a cheek, a
  // lip; occluded in the frame: another forehead marker, an eye's, a
  // cheek, the chin.
  const Seen ref = Observe(head, sim::HeadPose(), cam1_from_head, {3, 14, 26, 34}, StrayBlobs(head, 1, &rng), &rng);
  const Seen frame = Observe(head, talking, cam2_from_head, {6, 17, 29, 44},
                             {{-32, -20}, {32, -20}, StrayBlobs(head, 1, &rng)[0]}, &rng);
  const RigidPose truth = Relative(cam2_from_head, cam1_from_head);

  const auto t0 = std::chrono::steady_clock::now();
  auto match = MatchMarkers(ref.points, frame.points, MarkerMatchOptions());
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(match) << match.message();
  const Score s = Judge(head, talking, ref, frame, *match, truth);
  std::printf("%d markers; %zu reference and %zu frame points; %d common (%d unmoved by speech)\n", n,
              ref.points.size(), frame.points.size(), s.common, s.common_rigid);
  std::printf("matched %d rigid (%d unmoved + %d moved < 1.5 mm) + %d loose, %d wrong; second best %d; "
              "rms %.3f mm; pose %.3f deg, %.3f mm at the face; %d poses scored in %.1f ms\n",
              match->rigid_matched, s.matched_rigid, match->rigid_matched - s.matched_rigid,
              match->matched - match->rigid_matched, s.wrong, match->second_best, match->rms_mm, s.rotation_deg,
              s.face_mm, match->hypotheses, ms);
  EXPECT_EQ(s.wrong, 0);
  EXPECT_EQ(s.matched_rigid, s.common_rigid);
  EXPECT_EQ(match->matched, s.matched_rigid + s.matched_moved);
  // Every reference marker missing from the frame is reported, not placed.
  for (size_t i = 0; i < ref.points.size(); ++i) {
    if (ref.marker[i] < 0 || std::find(frame.marker.begin(), frame.marker.end(), ref.marker[i]) == frame.marker.end()) {
      EXPECT_EQ(match->frame_of_reference[i], -1) << "reference point " << i;
    }
  }
  // Spurious frame detections are left unexplained.
  for (size_t k = 0; k < frame.points.size(); ++k) {
    if (frame.marker[k] < 0) {
      EXPECT_EQ(match->reference_of_frame[k], -1) << "frame point " << k;
    }
  }
  EXPECT_LT(s.rotation_deg, 0.3);
  EXPECT_LT(s.face_mm, 0.3);
  // Unmoved markers alone: 0.21 mm per coordinate, 0.37 mm in 3D; the
  // markers speech moved by up to tolerance_mm (upper lip) add to it.
  EXPECT_LT(match->rms_mm, 0.75);

  // The same input gives the same answer.
  auto again = MatchMarkers(ref.points, frame.points, MarkerMatchOptions());
  ASSERT_TRUE(again);
  EXPECT_EQ(again->frame_of_reference, match->frame_of_reference);
  EXPECT_EQ(again->frame_from_reference.rotation, match->frame_from_reference.rotation);
}

TEST(MarkerMatch, ManyRandomPosesAreAllMatchedCorrectly) {
  const auto& head = Model();
  const int n = static_cast<int>(head.markers().size());
  int wrong = 0, blob_pairs = 0, common_rigid = 0, matched_rigid = 0, moved = 0, matched_moved = 0, worst_second = 0;
  double worst_deg = 0, worst_mm = 0, worst_ms = 0, total_ms = 0;
  // MATCH_SESSIONS=2000 runs a longer trial.
  const int kSessions = std::getenv("MATCH_SESSIONS") ? std::atoi(std::getenv("MATCH_SESSIONS")) : 200;
  for (int seed = 0; seed < kSessions; ++seed) {
    std::mt19937 rng(1000 + static_cast<uint32_t>(seed));
    const RigidPose cam1_from_head = CamFromHead(&rng, 5, 10);
    const RigidPose cam2_from_head = CamFromHead(&rng, 15, 40);
    sim::HeadPose talking;
    talking.articulation.jaw_open_mm = std::uniform_real_distribution<double>(0, 10)(rng);
    const Seen ref = Observe(head, sim::HeadPose(), cam1_from_head, RandomDrops(n, 4, &rng), StrayBlobs(head, 1, &rng), &rng);
    std::vector<cv::Vec2d> spurious = {{-32, -20}, {32, -20}};
    for (const auto& x : StrayBlobs(head, 2, &rng)) spurious.push_back(x);
    const Seen frame = Observe(head, talking, cam2_from_head, RandomDrops(n, 6, &rng), spurious, &rng);
    const auto t0 = std::chrono::steady_clock::now();
    auto match = MatchMarkers(ref.points, frame.points, MarkerMatchOptions());
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_TRUE(match) << "seed " << seed << ": " << match.message();
    const Score s = Judge(head, talking, ref, frame, *match, Relative(cam2_from_head, cam1_from_head));
    EXPECT_EQ(s.wrong, 0) << "seed " << seed;
    wrong += s.wrong;
    blob_pairs += s.blob_pairs;
    common_rigid += s.common_rigid;
    matched_rigid += s.matched_rigid;
    moved += s.common - s.common_rigid;
    matched_moved += s.matched_moved;
    worst_second = std::max(worst_second, match->second_best);
    worst_deg = std::max(worst_deg, s.rotation_deg);
    worst_mm = std::max(worst_mm, s.face_mm);
    worst_ms = std::max(worst_ms, ms);
    total_ms += ms;
  }
  std::printf("%d sessions: %d wrong, %d stray-blob pairs; unmoved markers seen in both matched %d of %d (%.2f%%); moved by speech "
              "%d of %d; worst second best %d; worst pose %.3f deg, %.3f mm at the face; %.2f ms mean, %.2f worst\n",
              kSessions, wrong, blob_pairs, matched_rigid, common_rigid, 100.0 * matched_rigid / common_rigid, matched_moved,
              moved, worst_second, worst_deg, worst_mm, total_ms / kSessions, worst_ms);
  EXPECT_EQ(wrong, 0);
  // An unmoved marker seen in both is missed only when its two noises
  // (0.21 mm per coordinate together) put it beyond 1.5 mm: 7 sigma.
  EXPECT_GE(matched_rigid, 0.99 * common_rigid);
  EXPECT_LT(worst_deg, 0.3);
  EXPECT_LT(worst_mm, 0.3);
}

TEST(MarkerMatch, ARandomCloudIsNotAFace) {
  const auto& head = Model();
  std::mt19937 rng(11);
  const Seen ref = Observe(head, sim::HeadPose(), CamFromHead(&rng, 0, 0), {}, {}, &rng);
  std::uniform_real_distribution<double> ux(-70, 70), uy(-100, 100), uz(490, 550);
  int worst = 0;
  for (int trial = 0; trial < 10; ++trial) {
    std::vector<Eigen::Vector3d> cloud;
    for (int i = 0; i < 50; ++i) cloud.emplace_back(ux(rng), uy(rng), uz(rng));
    auto match = MatchMarkers(ref.points, cloud, MarkerMatchOptions());
    ASSERT_FALSE(match);
    EXPECT_NE(match.message().find("of 47 reference and 50 frame markers"), std::string::npos) << match.message();
    EXPECT_NE(match.message().find("at least min_matched = 8"), std::string::npos) << match.message();
    worst = std::max(worst, std::atoi(match.message().c_str() + match.message().find("explains ") + 9));
    if (trial == 0) std::printf("%s\n", match.message().c_str());
  }
  std::printf("random clouds: the best rigid match explains at most %d markers\n", worst);
  EXPECT_LT(worst, MarkerMatchOptions().min_matched);
}

TEST(MarkerMatch, TooFewMarkersIsAnErrorNamingTheCounts) {
  const auto& head = Model();
  std::mt19937 rng(12);
  const Seen ref = Observe(head, sim::HeadPose(), CamFromHead(&rng, 0, 0), {}, {}, &rng);
  const Seen few = Observe(head, sim::HeadPose(), CamFromHead(&rng, 10, 20), RandomDrops(47, 42, &rng), {}, &rng);
  auto match = MatchMarkers(ref.points, few.points, MarkerMatchOptions());
  ASSERT_FALSE(match);
  EXPECT_NE(match.message().find("47 reference and 5 frame markers; at least min_matched = 8"), std::string::npos)
      << match.message();

  // Enough points, but only 6 of them markers: the rest are stray blobs.
  const Seen six = Observe(head, sim::HeadPose(), CamFromHead(&rng, 10, 20), RandomDrops(47, 41, &rng),
                           StrayBlobs(head, 6, &rng), &rng);
  match = MatchMarkers(ref.points, six.points, MarkerMatchOptions());
  ASSERT_FALSE(match);
  EXPECT_NE(match.message().find("of 47 reference and 12 frame markers within tolerance_mm = 1.5 mm"),
            std::string::npos)
      << match.message();
  std::printf("%s\n", match.message().c_str());
}

TEST(MarkerMatch, AConstellationSymmetricUnderARotationIsAmbiguous) {
  // Twelve markers on a ring every 30 degrees: turned by 30 degrees the
  // ring is itself, so which marker is which cannot be told.
  std::vector<Eigen::Vector3d> ring, turned;
  const Eigen::Matrix3d r = Eigen::AngleAxisd(0.1, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  for (int i = 0; i < 12; ++i) {
    const double a = i * M_PI / 6;
    ring.emplace_back(60 * std::cos(a), 60 * std::sin(a), 500);
    turned.push_back(r * ring.back() + Eigen::Vector3d(5, -10, 20));
  }
  auto match = MatchMarkers(ring, turned, MarkerMatchOptions());
  ASSERT_FALSE(match);
  EXPECT_NE(match.message().find("ambiguous: two different poses explain 12 and 12 of 12 reference"),
            std::string::npos)
      << match.message();
  std::printf("%s\n", match.message().c_str());
}

TEST(MarkerMatch, InvalidOptionsNameTheField) {
  const std::vector<Eigen::Vector3d> pts(10, Eigen::Vector3d::Zero());
  auto expect = [&](MarkerMatchOptions o, const std::string& field) {
    auto match = MatchMarkers(pts, pts, o);
    ASSERT_FALSE(match);
    EXPECT_NE(match.message().find(field + " must be"), std::string::npos) << match.message();
  };
  MarkerMatchOptions o;
  o.tolerance_mm = 0;
  expect(o, "tolerance_mm");
  o = MarkerMatchOptions();
  o.min_matched = 3;
  expect(o, "min_matched");
  o = MarkerMatchOptions();
  o.iterations = 0;
  expect(o, "iterations");
  o = MarkerMatchOptions();
  o.min_triplet_side_mm = -1;
  expect(o, "min_triplet_side_mm");
  o = MarkerMatchOptions();
  o.ambiguity_ratio = 1;
  expect(o, "ambiguity_ratio");
  o = MarkerMatchOptions();
  o.nonrigid_radius_mm = 1;
  expect(o, "nonrigid_radius_mm");
  o = MarkerMatchOptions();
  o.distinct_ratio = 0.5;
  expect(o, "distinct_ratio");
  o = MarkerMatchOptions();
  o.coherence_mm = -1;
  expect(o, "coherence_mm");
  o = MarkerMatchOptions();
  o.coherence_tolerance_mm = 0;
  expect(o, "coherence_tolerance_mm");

  std::vector<Eigen::Vector3d> bad = pts;
  bad[4].x() = std::nan("");
  auto match = MatchMarkers(pts, bad, MarkerMatchOptions());
  ASSERT_FALSE(match);
  EXPECT_NE(match.message().find("frame marker 4 is not finite"), std::string::npos) << match.message();
}

}  // namespace
}  // namespace articula::reg
