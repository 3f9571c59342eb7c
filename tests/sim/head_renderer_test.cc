// The fast head renderer against the reference renderer (which ray-marches
// every ray and shadow ray): same depths, same image away from edges.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "pipeline/codec/codec_factory.h"
#include "pipeline/sim/analytic_scene.h"
#include "pipeline/sim/default_rig.h"
#include "pipeline/sim/head_renderer.h"
#include "pipeline/speech/coarticulation.h"

namespace articula::sim {
namespace {

TEST(HeadRenderer, MatchesTheReferenceRenderer) {
  const Calibration calib = DefaultRigCalibration();
  codec::CodecOptions o;
  o.projector_size = calib.projector_size;
  auto codec = codec::CreateCodec(o);
  const cv::Mat1b pattern = (*codec)->GeneratePatterns()[0];
  HeadPose pose;
  pose.articulation = speech::PhoneTarget("aa");
  const Scene reference_scene = FaceScene(pose);
  RenderOptions noiseless;
  noiseless.read_noise = 0;
  noiseless.shot_noise = 0;
  const RenderedGroup ref = RenderPatterns(reference_scene, calib, {pattern}, noiseless);

  HeadRenderer renderer(calib, noiseless);
  HeadFrameScene scene;
  scene.head = reference_scene.heads[0];
  scene.wall_z_mm = 680;
  cv::Mat1b image;
  renderer.Render(scene, pattern, 1, &image);
  // A second frame warm-starts from the first and must give the same result.
  renderer.Render(scene, pattern, 1, &image);

  int n = 0, depth_ok = 0, grey_ok = 0;
  for (int y = 0; y < 480; ++y)
    for (int x = 0; x < 640; ++x) {
      if (ref.truth.edge(y, x)) continue;
      ++n;
      depth_ok += std::abs(renderer.depth()(y, x) - ref.truth.points_mm(y, x)[2]) < 0.05;
      grey_ok += std::abs(static_cast<int>(image(y, x)) - static_cast<int>(ref.frames[0](y, x))) <= 2;
    }
  ASSERT_GT(n, 250000);
  if (std::getenv("ARTICULA_DEBUG_DIR")) {
    cv::Mat1b diff(480, 640);
    for (int y = 0; y < 480; ++y)
      for (int x = 0; x < 640; ++x)
        diff(y, x) = cv::saturate_cast<uint8_t>(128 + 10 * (static_cast<int>(image(y, x)) - static_cast<int>(ref.frames[0](y, x))));
    cv::imwrite(std::string(std::getenv("ARTICULA_DEBUG_DIR")) + "/diff.png", diff);
  }
  std::printf("depth within 0.05 mm: %.3f%%, grey within 2 levels: %.3f%% of %d pixels away from edges\n",
              100.0 * depth_ok / n, 100.0 * grey_ok / n, n);
  EXPECT_GT(depth_ok, 0.995 * n);
  EXPECT_GT(grey_ok, 0.98 * n);
}

// The camera response: with gamma 2 a noise-free pixel reads
// 255 sqrt(I / 255) of the linear intensity I (rounded, clipped).
// TraceGeometry settles most rays in a single-precision vectorised kernel
// (head_row_kernel.h); what it gives must be what the exact double path
// gives. Both stop Newton at a 5 micrometre residual, so where the surface
// faces the camera (|slope| >= 0.5) their depths agree within 2 x 10 um.
TEST(HeadRenderer, RowKernelMatchesTheExactPath) {
  const Calibration calib = DefaultRigCalibration();
  codec::CodecOptions o;
  o.projector_size = calib.projector_size;
  const cv::Mat1b pattern = (*codec::CreateCodec(o))->GeneratePatterns()[1];
  HeadPose pose;
  pose.articulation = speech::PhoneTarget("aa");
  HeadFrameScene scene;
  scene.head = FaceScene(pose).heads[0];
  scene.wall_z_mm = 680;
  RenderOptions options;

  HeadRenderer exact(calib, options);
  cv::Mat1b exact_image;
  exact.Render(scene, pattern, 7, &exact_image);
  exact.Render(scene, pattern, 7, &exact_image);

  // The head arriving at the scene's pose at 8 mm/s (a sway), so that the
  // warm starts are extrapolated as in a session.
  HeadRenderer fast(calib, options);
  FrameGeometry g;
  for (double dx : {-0.4, -0.2, 0.0}) {
    HeadFrameScene moved = scene;
    moved.head.cam_from_head_translation_mm[0] += dx;
    fast.TraceGeometry(moved, &g);
  }
  cv::Mat1b fast_image;
  fast.RenderBetween(g, g, 0.0, scene, PreparedPattern(pattern), 7, &fast_image);

  int head = 0, close = 0, grey_same = 0;
  for (int y = 1; y < 479; ++y)
    for (int x = 1; x < 639; ++x) {
      const float d = exact.depth()(y, x);
      if (d > 650) continue;  // the wall
      // Away from depth edges (the exact path's own neighbours within 2 mm).
      bool edge = false;
      for (int k = -1; k <= 1; ++k)
        for (int j = -1; j <= 1; ++j) edge |= std::abs(exact.depth()(y + k, x + j) - d) > 2.0f;
      if (edge) continue;
      ++head;
      close += std::abs(g.depth(y, x) - d) < 0.02f;
      grey_same += std::abs(static_cast<int>(fast_image(y, x)) - static_cast<int>(exact_image(y, x))) <= 1;
    }
  std::printf("row kernel settled %lld px; of %d head px: depth within 0.02 mm %.3f%%, grey within 1 level %.3f%%\n",
              static_cast<long long>(fast.last_settled_pixels()), head, 100.0 * close / head, 100.0 * grey_same / head);
  ASSERT_GT(head, 80000);
  EXPECT_GT(fast.last_settled_pixels(), head * 8 / 10);  // the kernel, not the exact path, did most of it
  EXPECT_GE(close, head * 999 / 1000);
  EXPECT_GE(grey_same, head * 999 / 1000);
}

TEST(HeadRenderer, GammaBendsTheResponse) {
  const Calibration calib = DefaultRigCalibration();
  codec::CodecOptions o;
  o.projector_size = calib.projector_size;
  const cv::Mat1b pattern = (*codec::CreateCodec(o))->GeneratePatterns()[0];
  HeadPose pose;
  HeadFrameScene scene;
  scene.head = FaceScene(pose).heads[0];
  RenderOptions linear;
  linear.read_noise = 0;
  linear.shot_noise = 0;
  RenderOptions bent = linear;
  bent.gamma = 2;
  HeadRenderer a(calib, linear), b(calib, bent);
  cv::Mat1b la, gb;
  a.Render(scene, pattern, 1, &la);
  b.Render(scene, pattern, 1, &gb);
  int n = 0, ok = 0;
  for (int y = 0; y < 480; y += 3)
    for (int x = 0; x < 640; x += 3) {
      const double want = std::min(255.0, 255.0 * std::sqrt(std::max<double>(a.clean()(y, x), 0) / 255.0));
      ++n;
      ok += std::abs(gb(y, x) - want) <= 0.5 + 1e-3;
    }
  EXPECT_EQ(ok, n);
  EXPECT_GT(cv::mean(gb)[0], cv::mean(la)[0] + 20);  // gamma 2 brightens the dark half of the range
}

}  // namespace
}  // namespace articula::sim
