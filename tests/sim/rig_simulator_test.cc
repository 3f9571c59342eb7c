// The virtual rig end to end: simulated groups of a speaking face are
// decoded and triangulated by the pipeline and scored against the rig's
// ground truth, for the default codec and for gray and ps2x3, with the head
// moving within each group and with each group frozen (the control).
//
// Bounds. The RMS point error over valid pixels that are lit and away from
// discontinuities must match the per-pixel prediction from the simulated
// camera noise (tests/support/noise_bound.h; derivation in
// tests/triangulate/roundtrip_test.cc) within 15% for frozen groups (second
// order terms and the RMS's sampling; measured 1-6%) and 25% with motion
// (the head moves up to ~0.1 mm and the lips up to ~1 mm between a group's
// frames and its reference instant; measured 2-10%). Pixels beyond 6 sigma
// are outliers, counted by the 5 mm rule instead. At least 98% of those lit,
// clean pixels are valid (the mask rejects low modulation: irises, the
// mouth's cavity and grazing flanks; measured 98.5% for the phase codecs).
// Under 0.5% of valid pixels may be off by more than 5 mm; where they are
// (material, and whether at a discontinuity) is printed.
#include <cmath>
#include <map>
#include <string>
#include <tuple>

#include <gtest/gtest.h>

#include "pipeline/codec/codec_factory.h"
#include "pipeline/sim/head_renderer.h"
#include "pipeline/sim/rig_simulator.h"
#include "pipeline/triangulate/triangulator.h"
#include "tests/support/noise_bound.h"
#include "tests/support/harvard_phones.h"

namespace articula::sim {
namespace {

using ::articula::testing::HarvardOnePhones;

struct Score {
  int clean = 0, clean_valid = 0, valid = 0, far = 0;
  double sum_e2 = 0, sum_pred2 = 0;
  int n = 0;
  std::map<std::string, int> far_where;
};

using Param = std::tuple<std::string, bool>;

class RigAccuracy : public ::testing::TestWithParam<Param> {};

TEST_P(RigAccuracy, DepthAgainstGroundTruth) {
  const auto& [codec_name, motion] = GetParam();
    const HeadScript head_script(speech::Coarticulation(HarvardOnePhones(), speech::CoarticulationOptions()), HeadMotionOptions(), 3);
  RigSimulatorOptions options;
  options.codec.name = codec_name;
  options.motion_within_group = motion;
  options.seed = 11;
  auto sim = RigSimulator::Create(options, &head_script);
  ASSERT_TRUE(sim) << sim.message();
  auto codec = codec::CreateCodec((*sim)->codec());
  ASSERT_TRUE(codec);
  auto tri = Triangulator::Create((*sim)->calibration());
  ASSERT_TRUE(tri);
  testing::NoiseBound bound((*sim)->calibration(), codec_name, options.render);
  const int n = (*sim)->pattern_count();
  // Groups spread over the sentence: reference instants 0.3 s apart from
  // 0.25 s (the first word) on.
  const int groups = n > 6 ? 6 : 8;
  Score s;
  for (int g = 0; g < groups; ++g) {
    const uint64_t group = static_cast<uint64_t>(std::lround((0.25 + 0.3 * g) * options.frame_rate_hz / n));
    std::vector<cv::Mat> frames;
    for (int j = 0; j < n; ++j) {
      CameraFrame f;
      (*sim)->RenderFrame(group * n + j, &f);
      frames.push_back(f.image);
    }
    GroupTruth truth;
    (*sim)->RenderTruth(group, &truth);
    codec::DecodedGroup decoded;
    ASSERT_TRUE((*codec)->Decode(frames, &decoded));
    DepthField depth;
    ASSERT_TRUE(tri->Triangulate(&decoded, &depth));
    bound.Prepare(depth);
    const GroundTruth& gt = truth.truth.truth;
    for (int y = 0; y < depth.height(); ++y)
      for (int x = 0; x < depth.width(); ++x) {
        const bool clean = gt.lit(y, x) && !gt.edge(y, x);
        s.clean += clean;
        if (!depth.valid(y, x)) continue;
        ++s.valid;
        s.clean_valid += clean;
        const double e = cv::norm(cv::Vec3d(depth.points_mm(y, x)) - cv::Vec3d(gt.points_mm(y, x)));
        if (e > 5) {
          ++s.far;
          const char* names[] = {"wall", "skin", "lip", "marker", "eye", "iris", "teeth", "tongue", "cavity"};
          s.far_where[std::string(names[truth.truth.material(y, x)]) + (gt.edge(y, x) ? "/edge" : "")]++;
        }
        if (!clean) continue;
        const double sigma = bound.Sigma(y, x);
        if (!std::isfinite(sigma) || e > 6 * sigma) continue;
        s.sum_e2 += e * e;
        s.sum_pred2 += sigma * sigma;
        ++s.n;
      }
  }
  const double rms = std::sqrt(s.sum_e2 / s.n), predicted = std::sqrt(s.sum_pred2 / s.n);
  std::string where;
  for (const auto& [k, v] : s.far_where) where += " " + k + ":" + std::to_string(v);
  std::printf("%-6s motion %-3s rms %.3f mm predicted %.3f  valid %.2f%% of lit clean  >5mm %.3f%% (%s )\n",
              codec_name.c_str(), motion ? "on" : "off", rms, predicted, 100.0 * s.clean_valid / s.clean,
              100.0 * s.far / s.valid, where.c_str());
  ASSERT_GT(s.n, 200000);
  EXPECT_LT(rms, (motion ? 1.25 : 1.15) * predicted);
  EXPECT_GE(s.clean_valid, 0.98 * s.clean);
  EXPECT_LT(s.far, 0.005 * s.valid);
  if (codec_name == "ps3+2") {
    EXPECT_LT(predicted, 0.45);  // the rig's design: well under 0.5 mm
  }
}

// Markers: the truth's surface coordinates at a visible marker's pixel are
// the marker's own material coordinates (the correspondence is exact up to a
// pixel's footprint, 0.42 mm at 500 mm, and the marker is 3 mm across), and
// a frontal face shows nearly all of them to the camera (visibility is the
// camera's; a marker in a projector shadow is still visible).
TEST(RigSimulator, MarkersAndSurfaceCoordinates) {
  const HeadScript head_script(speech::Coarticulation(HarvardOnePhones(), speech::CoarticulationOptions()), HeadMotionOptions(), 3);
  auto sim = RigSimulator::Create(RigSimulatorOptions(), &head_script);
  ASSERT_TRUE(sim) << sim.message();
  for (uint64_t group : {10u, 60u}) {
    GroupTruth t;
    (*sim)->RenderTruth(group, &t);
    ASSERT_EQ(t.markers.size(), (*sim)->head().markers().size());
    int visible = 0;
    for (size_t i = 0; i < t.markers.size(); ++i) {
      const MarkerTruth& m = t.markers[i];
      if (!m.visible) continue;
      ++visible;
      const int x = static_cast<int>(std::lround(m.pixel.x)), y = static_cast<int>(std::lround(m.pixel.y));
      const cv::Vec2f xy = t.truth.surface_xy(y, x);
      EXPECT_LT(cv::norm(cv::Vec2d(xy) - (*sim)->head().markers()[i]), 1.0) << "marker " << i;
      EXPECT_EQ(t.truth.material(y, x), static_cast<uint8_t>(Material::kMarker)) << "marker " << i;
    }
    EXPECT_GE(visible, 44) << "group " << group;
    EXPECT_EQ(t.time_ns, (*sim)->FrameTimeNs(group * 5 + 2));
  }
}

// Frames between reference instants are interpolated; against frames
// rendered exactly at their own instant (face shape, pose and shadows of
// that instant; noise-free), while the jaw moves fastest in the sentence.
TEST(RigSimulator, InterpolatedFramesMatchExactOnes) {
  const HeadScript head_script(speech::Coarticulation(HarvardOnePhones(), speech::CoarticulationOptions()), HeadMotionOptions(), 3);
  RigSimulatorOptions options;
  options.render.read_noise = 0;
  options.render.shot_noise = 0;
  options.projector_defocus_px = 0;  // the exact renderer samples the raw pattern
  auto sim = RigSimulator::Create(options, &head_script);
  ASSERT_TRUE(sim) << sim.message();
  auto codec = codec::CreateCodec((*sim)->codec());
  const auto patterns = (*codec)->GeneratePatterns();
  HeadRenderer exact((*sim)->calibration(), options.render);
  const HeadModel head;
  // Find the frame of fastest jaw motion in 1.0-2.5 s.
  uint64_t worst = 0;
  double speed = 0;
  for (uint64_t i = 200; i < 500; ++i) {
    const double t = i / 200.0, v = std::abs(head_script.At(t + 0.0025).head.articulation.jaw_open_mm -
                                             head_script.At(t - 0.0025).head.articulation.jaw_open_mm);
    if (i % 5 != 2 && v > speed) {
      speed = v;
      worst = i;
    }
  }
  std::printf("jaw moves %.2f mm in the 5 ms around frame %llu\n", speed, static_cast<unsigned long long>(worst));
  int within2 = 0, within8 = 0, n = 0;
  for (uint64_t i = worst - 2; i <= worst + 2; ++i) {
    CameraFrame f;
    for (uint64_t k = (i / 5 - 1) * 5; k <= i; ++k) (*sim)->RenderFrame(k, &f);  // in order, as a session
    const ScenePose pose = head_script.At(((*sim)->FrameTimeNs(i)) * 1e-9);
    HeadFrameScene scene;
    scene.head.map = BuildHeightMap(head, pose.head);
    scene.head.cam_from_head_rotation = pose.cam_from_head_rotation;
    scene.head.cam_from_head_translation_mm = pose.cam_from_head_translation_mm;
    cv::Mat1b want;
    exact.Render(scene, patterns[i % 5], 0, &want);
    for (int y = 0; y < 480; ++y)
      for (int x = 0; x < 640; ++x) {
        const int d = std::abs(static_cast<int>(f.image(y, x)) - static_cast<int>(want(y, x)));
        within2 += d <= 2;
        within8 += d <= 8;
        ++n;
      }
  }
  std::printf("interpolated vs exact: %.3f%% within 2 grey levels, %.3f%% within 8\n", 100.0 * within2 / n,
              100.0 * within8 / n);
  EXPECT_GT(within2, 0.98 * n);
  EXPECT_GT(within8, 0.995 * n);
}

// Frames asked for out of order (a replay seeking backwards) are the same
// frames as in order.
TEST(RigSimulator, FramesDoNotDependOnTheOrderAsked) {
  const HeadScript head_script(speech::Coarticulation(HarvardOnePhones(), speech::CoarticulationOptions()), HeadMotionOptions(), 3);
  auto forward = RigSimulator::Create(RigSimulatorOptions(), &head_script);
  auto backward = RigSimulator::Create(RigSimulatorOptions(), &head_script);
  ASSERT_TRUE(forward && backward);
  std::vector<cv::Mat1b> want;
  for (uint64_t i = 40; i < 60; ++i) {
    CameraFrame f;
    (*forward)->RenderFrame(i, &f);
    want.push_back(f.image.clone());
  }
  int differing = 0;
  for (uint64_t i = 60; i-- > 40;) {
    CameraFrame f;
    (*backward)->RenderFrame(i, &f);
    // Warm starts differ, so Newton stops a few micrometres elsewhere: a
    // grey level here and there, nothing more.
    cv::Mat1b diff;
    cv::absdiff(f.image, want[i - 40], diff);
    differing += cv::countNonZero(diff > 1);
  }
  std::printf("frames 59..40 backwards: %d pixels off by 2 or more grey levels in 20 frames\n", differing);
  EXPECT_LT(differing, 20 * 640 * 480 / 1000) << "more than 0.1% of pixels off by 2+ levels";
}

INSTANTIATE_TEST_SUITE_P(Codecs, RigAccuracy,
                         ::testing::Combine(::testing::Values("ps3+2", "gray", "ps2x3"), ::testing::Bool()),
                         [](const auto& info) {
                           std::string name = std::get<0>(info.param) + (std::get<1>(info.param) ? "_moving" : "_static");
                           for (char& ch : name)
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           return name;
                         });

}  // namespace
}  // namespace articula::sim
