// The one frame whose registration is known exactly: the reference frame
// itself. Registered to the reference made from it, as the command line
// and the live registration do (markers found by their constellation) and
// from the reference's own markers, it must come out as the identity pose,
// every marker found where it is, zero flow, every reference vertex placed
// at its own place. Each step is checked against the reference's own data,
// so that a failure names the step that changed the frame.
#include "pipeline/register/registration.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "pipeline/register/sequence_registrar.h"
#include "tests/support/virtual_rig.h"

namespace articula::reg {
namespace {

using articula::testing::VirtualRig;

int MasksDiffer(const cv::Mat1b& a, const cv::Mat1b& b) {
  int n = 0;
  for (int y = 0; y < a.rows; ++y)
    for (int x = 0; x < a.cols; ++x) n += (a(y, x) != 0) != (b(y, x) != 0) ? 1 : 0;
  return n;
}

// Tolerances. The pose is fitted in double precision to points equal to
// the reference's: 1e-9 of the identity and 1e-6 mm are far below any
// error that moves a pixel. A vertex is the same double point cast to float
// on both sides; if the two casts ever differed it would be by float
// rounding, an ulp of a coordinate under 1024 mm being 6.1e-5 mm. (The
// vertices on the crop's right and lower edges are placed only where the
// flow is exactly zero: off its cell a sample needs the next cell too.)
constexpr double kRotation = 1e-9, kTranslationMm = 1e-6, kVertexMm = 1e-4, kFlowCells = 1e-6;

void ExpectIdentity(const ReferenceFace& ref, const FrameRegistration& f) {
  // 1. Markers: every one found, exactly where the reference has it.
  ASSERT_EQ(f.markers.size(), ref.markers.size());
  int lost = 0;
  double worst_px = 0;
  for (size_t i = 0; i < ref.markers.size(); ++i) {
    if (!f.markers[i].found) {
      ++lost;
      continue;
    }
    worst_px = std::max(worst_px, cv::norm(f.markers[i].pixel - ref.markers[i].pixel));
  }
  EXPECT_EQ(lost, 0) << "of " << ref.markers.size() << " markers";
  EXPECT_LE(worst_px, 1e-9);
  // 2. The pose.
  const double rotation = (f.frame_from_reference.rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  EXPECT_LE(rotation, kRotation);
  EXPECT_LE(f.frame_from_reference.translation.norm(), kTranslationMm);
  EXPECT_EQ(f.rigid.inliers, ref.roles.rigid_count);
  // 3. Preprocessing: the frame comes out as the reference did.
  EXPECT_EQ(MasksDiffer(f.depth.valid, ref.depth.valid), 0) << "pixels valid in one of the two";
  double worst_z = 0;
  for (int y = 0; y < ref.depth.valid.rows; ++y)
    for (int x = 0; x < ref.depth.valid.cols; ++x)
      if (ref.depth.valid(y, x) && f.depth.valid(y, x))
        worst_z = std::max(worst_z, cv::norm(f.depth.points_mm(y, x) - ref.depth.points_mm(y, x)));
  EXPECT_EQ(worst_z, 0);
  // 4. The map onto the grid.
  EXPECT_EQ(MasksDiffer(f.image.valid, ref.image.valid), 0) << "cells valid in one of the two";
  double worst_cell = 0;
  for (int r = 0; r < ref.image.valid.rows; ++r)
    for (int c = 0; c < ref.image.valid.cols; ++c)
      if (ref.image.valid(r, c) && f.image.valid(r, c))
        worst_cell = std::max({worst_cell, std::abs(static_cast<double>(f.image.radius(r, c) - ref.image.radius(r, c))),
                               std::abs(static_cast<double>(f.image.grey(r, c) - ref.image.grey(r, c)))});
  EXPECT_LE(worst_cell, 1e-4);
  // 5. The flow, and the markers' guess it started from.
  double initial = 0, flow = 0;
  cv::minMaxLoc(cv::abs(f.initial_flow.reshape(1)), nullptr, &initial);
  cv::minMaxLoc(cv::abs(f.flow.flow.reshape(1)), nullptr, &flow);
  EXPECT_LE(initial, kFlowCells);
  EXPECT_LE(flow, kFlowCells);
  // 6. Every vertex placed at its own place, with its own grey.
  const size_t v = ref.vertex_cells.size();
  EXPECT_EQ(f.valid_vertices, static_cast<int>(v));
  double worst_mm = 0, worst_grey = 0;
  for (size_t i = 0; i < v; ++i) {
    if (!f.vertex_valid[i]) continue;
    const Eigen::Vector3f p(f.shape[3 * i], f.shape[3 * i + 1], f.shape[3 * i + 2]);
    worst_mm = std::max(worst_mm, static_cast<double>((p - ref.mesh.vertices_mm[i]).norm()));
    worst_grey = std::max(worst_grey, std::abs(static_cast<double>(f.texture[i]) - ref.mesh.grey[i]));
  }
  EXPECT_LE(worst_mm, kVertexMm);
  EXPECT_LE(worst_grey, 0.5);  // the mesh's grey is the cell's rounded to a whole level
  std::printf("%zu markers, %d lost, worst %.3g px; pose |R - I| %.3g, |t| %.3g mm; %d of %zu vertices, "
              "worst %.3g mm; flow at most %.3g cells\n",
              ref.markers.size(), lost, worst_px, rotation, f.frame_from_reference.translation.norm(),
              f.valid_vertices, v, worst_mm, flow);
}

// 3D frame 0 (lips together) and 3D frame 50 ("aa", the mouth open, so
// teeth removed and the mouth filled) of the tests' speaking head.
class ReferenceSelf : public ::testing::TestWithParam<int> {};

TEST_P(ReferenceSelf, TheReferenceFrameRegistersAsTheIdentity) {
  VirtualRig rig(true, sim::HeadMotionOptions(), 11);
  ASSERT_TRUE(rig.ok());
  const RegistrationOptions options;
  DepthField d;
  sim::GroupTruth truth;
  rig.Reconstruct(static_cast<uint64_t>(GetParam()), &d, &truth);
  auto ref = MakeReference(d, rig.sim().calibration().camera_matrix, options);
  ASSERT_TRUE(ref) << ref.message();
  std::printf("3D frame %d, mouth open %.1f mm: ", GetParam(), rig.sim().head().Mouth(truth.pose.head).aperture_mm());
  // As `articula register` and the live stage do: markers found afresh.
  {
    SequenceRegistrar registrar(*ref, options);
    FrameRegistration f;
    ASSERT_TRUE(registrar.Register(d, &f));
    ExpectIdentity(*ref, f);
  }
  // From the reference's own markers, as a registrar started on the
  // reference frame is.
  {
    Registrar registrar(*ref, options, ReferenceMarkers(*ref));
    FrameRegistration f;
    ASSERT_TRUE(registrar.Register(d, &f));
    ExpectIdentity(*ref, f);
  }
}

INSTANTIATE_TEST_SUITE_P(Frames, ReferenceSelf, ::testing::Values(0, 50), [](const ::testing::TestParamInfo<int>& info) {
  return "frame" + std::to_string(info.param);
});

}  // namespace
}  // namespace articula::reg
