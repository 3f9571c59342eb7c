// Markers: found in a texture as bright blobs at their centres; followed by
// template matching to sub-pixel; reported lost when they leave the search
// window or are covered; on the virtual rig, the painted markers are found
// where the ground truth puts them and followed as the head moves.
#include "pipeline/register/markers.h"

#include <cmath>

#include <gtest/gtest.h>

#include "pipeline/codec/codec_factory.h"
#include "pipeline/sim/head_script.h"
#include "pipeline/sim/rig_simulator.h"
#include "pipeline/triangulate/triangulator.h"

namespace articula::reg {
namespace {

// A grey texture with a shading gradient and Gaussian blobs (sigma 1.3 px,
// 90 levels: a 3 mm marker at 0.4 mm per pixel, blurred by the optics).
DepthField Blobs(const std::vector<cv::Point2d>& at) {
  DepthField d;
  d.texture = cv::Mat1b(200, 300);
  d.valid = cv::Mat1b(200, 300, uint8_t{255});
  d.points_mm = cv::Mat3f(200, 300, cv::Vec3f(0, 0, 500));
  for (int y = 0; y < 200; ++y)
    for (int x = 0; x < 300; ++x) {
      double g = 90 + 0.2 * x;
      for (const auto& p : at) g += 90 * std::exp(-((x - p.x) * (x - p.x) + (y - p.y) * (y - p.y)) / (2 * 1.3 * 1.3));
      d.texture(y, x) = cv::saturate_cast<uint8_t>(g);
    }
  return d;
}

TEST(Markers, DetectsBlobsAtTheirCentres) {
  const std::vector<cv::Point2d> truth = {{50.3, 40.7}, {150.5, 100.2}, {240.8, 160.4}, {80.1, 150.9}};
  auto found = DetectMarkers(Blobs(truth), MarkerDetectOptions());
  ASSERT_TRUE(found) << found.message();
  ASSERT_EQ(found->size(), truth.size());
  for (const auto& t : truth) {
    double best = 1e9;
    for (const auto& m : *found) best = std::min(best, std::hypot(m.pixel.x - t.x, m.pixel.y - t.y));
    EXPECT_LT(best, 0.1) << t;  // the weighted centre of a symmetric blob
  }
}

TEST(Markers, TracksSubPixelMotionAndReportsTheLostOnes) {
  const std::vector<cv::Point2d> before = {{50.3, 40.7}, {150.5, 100.2}, {240.8, 160.4}, {80.1, 150.9}};
  std::vector<cv::Point2d> after = before;
  after[0] += cv::Point2d(1.35, -0.6);  // moved within the window
  after[1] += cv::Point2d(-2.8, 2.25);
  after[2] += cv::Point2d(9, 0);         // beyond the 20x20 window's reach (5 px each way)
  after.erase(after.begin() + 3);        // covered: gone from the texture
  const DepthField a = Blobs(before), b = Blobs(after);
  std::vector<TrackedMarker> start;
  for (const auto& p : before) start.push_back({p, true, 0});
  const auto tracked = TrackMarkers(a.texture, start, b.texture, MarkerTrackOptions());
  ASSERT_EQ(tracked.size(), 4u);
  for (int i = 0; i < 2; ++i) {
    ASSERT_TRUE(tracked[i].found) << i;
    EXPECT_NEAR(tracked[i].pixel.x, after[i].x, 0.1) << i;
    EXPECT_NEAR(tracked[i].pixel.y, after[i].y, 0.1) << i;
  }
  EXPECT_FALSE(tracked[2].found);
  EXPECT_FALSE(tracked[3].found);
  // A lost marker stays lost.
  const auto again = TrackMarkers(b.texture, tracked, b.texture, MarkerTrackOptions());
  EXPECT_TRUE(again[0].found);
  EXPECT_FALSE(again[3].found);
}

// A template searched for in its own texture at its own place matches
// exactly and is found exactly there, sub-pixel centre and all; with a
// mask, what differs outside it is not compared.
TEST(Markers, AnExactMatchIsFoundExactlyAndTheMaskLimitsTheComparison) {
  const std::vector<cv::Point2d> at = {{50.37, 40.71}, {150.52, 100.23}};
  const DepthField a = Blobs(at);
  const auto self = TrackMarkersFrom(a.texture, at, a.texture, at, MarkerTrackOptions());
  for (size_t i = 0; i < at.size(); ++i) {
    ASSERT_TRUE(self[i].found) << i;
    EXPECT_EQ(self[i].pixel, at[i]) << i;
    EXPECT_EQ(self[i].mean_sqdiff, 0) << i;
  }
  // The template's left column changed in the next texture: unmasked the
  // match is no longer exact, masked out it is.
  cv::Mat1b next = a.texture.clone(), mask(a.texture.size(), uint8_t{255});
  for (const auto& p : at) {
    const int x = static_cast<int>(std::lround(p.x - 5));
    for (int y = static_cast<int>(std::lround(p.y - 5)); y < std::lround(p.y - 5) + 10; ++y) {
      next(y, x) = 0;
      mask(y, x) = 0;
    }
  }
  const auto unmasked = TrackMarkersFrom(a.texture, at, next, at, MarkerTrackOptions());
  const auto masked = TrackMarkersFrom(a.texture, at, next, at, MarkerTrackOptions(), nullptr, &mask);
  for (size_t i = 0; i < at.size(); ++i) {
    EXPECT_GT(unmasked[i].mean_sqdiff, 0) << i;
    ASSERT_TRUE(masked[i].found) << i;
    EXPECT_EQ(masked[i].pixel, at[i]) << i;
  }
}

TEST(Markers, APointNeedsValidSurfaceAroundIt) {
  DepthField d = Blobs({});
  Eigen::Vector3d p;
  EXPECT_TRUE(MarkerPoint(d, {10.5, 10.5}, &p));
  EXPECT_NEAR(p.z(), 500, 1e-9);
  d.valid(11, 11) = 0;
  EXPECT_FALSE(MarkerPoint(d, {10.5, 10.5}, &p));
  EXPECT_FALSE(MarkerPoint(d, {299.5, 10}, &p));
}

// The virtual rig's painted markers (3 mm, white) on the reconstructed
// texture: found where the ground truth puts them, and followed across
// 3D frames while the head sways.
TEST(Markers, OnTheVirtualRigTheyAreFoundAndFollowed) {
  const sim::HeadScript still(std::nullopt, sim::HeadMotionOptions(), 5);
  auto sim = sim::RigSimulator::Create(sim::RigSimulatorOptions(), &still);
  ASSERT_TRUE(sim) << sim.message();
  auto codec = codec::CreateCodec((*sim)->codec());
  auto tri = Triangulator::Create((*sim)->calibration());
  const int n = (*sim)->pattern_count();
  const auto reconstruct = [&](uint64_t group, DepthField* depth, sim::GroupTruth* truth) {
    std::vector<cv::Mat> frames;
    for (int j = 0; j < n; ++j) {
      CameraFrame f;
      (*sim)->RenderFrame(group * n + j, &f);
      frames.push_back(f.image.clone());
    }
    codec::DecodedGroup decoded;
    ASSERT_TRUE((*codec)->Decode(frames, &decoded));
    ASSERT_TRUE(tri->Triangulate(&decoded, depth));
    (*sim)->RenderTruth(group, truth);
  };
  DepthField d0;
  sim::GroupTruth t0;
  reconstruct(0, &d0, &t0);
  auto found = DetectMarkers(d0, MarkerDetectOptions());
  ASSERT_TRUE(found) << found.message();
  // The markers on lit surface: at least three quarters of the pixels
  // within 4 px of the truth are valid (the others sit in a projector
  // shadow: no depth, of no use to the rigid fit, and cut in the texture).
  int lit = 0, matched_lit = 0, matched = 0;
  std::vector<double> detection_errors;
  std::vector<TrackedMarker> start(t0.markers.size());
  for (size_t i = 0; i < t0.markers.size(); ++i) {
    const auto& m = t0.markers[i];
    if (!m.visible) continue;
    const int x = static_cast<int>(std::lround(m.pixel.x)), y = static_cast<int>(std::lround(m.pixel.y));
    const bool on_lit = cv::countNonZero(d0.valid(cv::Rect(x - 4, y - 4, 9, 9))) >= 0.75 * 81;
    lit += on_lit ? 1 : 0;
    for (const auto& f : *found) {
      const double e = std::hypot(f.pixel.x - m.pixel.x, f.pixel.y - m.pixel.y);
      if (e < 1.0) {
        ++matched;
        matched_lit += on_lit ? 1 : 0;
        detection_errors.push_back(e);
        start[i] = {f.pixel, true, 0};
        break;
      }
    }
  }
  // Any other detection is the white of an eye (a small bright blob too; it
  // moves with the head, so the rigid fit is not misled by it).
  int elsewhere = 0;
  for (const auto& f : *found) {
    bool near = false;
    for (const auto& m : t0.markers) near |= std::hypot(f.pixel.x - m.pixel.x, f.pixel.y - m.pixel.y) < 2.0;
    if (near) continue;
    ++elsewhere;
    const auto material = static_cast<sim::Material>(
        t0.truth.material(static_cast<int>(std::lround(f.pixel.y)), static_cast<int>(std::lround(f.pixel.x))));
    EXPECT_EQ(material, sim::Material::kEye) << "a detection at " << f.pixel << " is no marker and no eye";
  }
  std::sort(detection_errors.begin(), detection_errors.end());
  std::printf("markers: %d visible on lit surface, %d of them found (%d in all), median error %.3f px; %d eyes\n", lit,
              matched_lit, matched, detection_errors[detection_errors.size() / 2], elsewhere);
  EXPECT_GE(matched_lit, 0.9 * lit);
  EXPECT_LE(detection_errors[detection_errors.size() / 2], 0.3);
  EXPECT_LE(elsewhere, 2);

  // Followed over 8 3D frames (0.2 s of sway), each from the last.
  std::vector<TrackedMarker> current = start;
  DepthField previous = d0;
  std::vector<double> errors;
  for (uint64_t g = 1; g <= 8; ++g) {
    DepthField d;
    sim::GroupTruth t;
    reconstruct(g, &d, &t);
    current = TrackMarkers(previous.texture, current, d.texture, MarkerTrackOptions(), &d.valid);
    for (size_t i = 0; i < current.size(); ++i) {
      if (!current[i].found || !t.markers[i].visible) continue;
      errors.push_back(std::hypot(current[i].pixel.x - t.markers[i].pixel.x, current[i].pixel.y - t.markers[i].pixel.y));
    }
    previous = d;
  }
  ASSERT_FALSE(errors.empty());
  std::sort(errors.begin(), errors.end());
  const double median = errors[errors.size() / 2], worst = errors.back();
  const double p95 = errors[static_cast<size_t>(0.95 * static_cast<double>(errors.size()))];
  std::printf("tracked over 8 3D frames: %zu positions, median error %.3f px, 95th %.3f px, worst %.3f px\n",
              errors.size(), median, p95, worst);
  // Sub-pixel matching of a 3 mm blob under camera noise is good to a few
  // tenths of a pixel; a marker whose window a shadow crosses is lost, not
  // drifted, so none strays more than about a pixel.
  EXPECT_LT(median, 0.5);
  EXPECT_LT(p95, 1.0);
  EXPECT_LT(worst, 1.5);
  EXPECT_GE(errors.size(), static_cast<size_t>(8 * 0.75 * matched));
}

}  // namespace
}  // namespace articula::reg
