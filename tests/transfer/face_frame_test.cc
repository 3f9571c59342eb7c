// A target face's units and orientation found from its shape: the rig's
// second person exported in metres, y up, facing +z, and the same mesh
// stored in millimetres, y down or facing -z; the found turn brings every
// one back to head coordinates. A shape without a nose, or a size that is
// neither, is one error saying what to pass; given options are obeyed.
#include <gtest/gtest.h>

#include "pipeline/sim/head_model.h"
#include "pipeline/sim/neutral_mesh.h"
#include "pipeline/transfer/face_frame.h"

namespace articula::transfer {
namespace {

sim::NeutralMesh PersonB() { return *sim::MakeNeutralMesh(sim::HeadModel(sim::Identity::PersonB())); }

// The head-coordinate mesh stored with units `scale` (per mm), up `su` * y, facing `sf` * z.
Mesh Stored(const Mesh& head, float scale, int su, int sf) {
  Mesh m = head;
  for (Eigen::Vector3f& v : m.vertices_mm) {
    // head x = su sf x_t, y = -su y_t, z = -sf z_t (face_frame.cc's rotation), so:
    v = Eigen::Vector3f(su * sf * v.x(), -su * v.y(), -sf * v.z()) * scale;
  }
  return m;
}

TEST(FaceFrame, FindsUnitsUpAndFacingOfEveryStorage) {
  const sim::NeutralMesh b = PersonB();
  struct Case {
    float scale;
    int su, sf;
    const char *units, *up, *facing;
  };
  for (const Case& c : {Case{0.001f, 1, 1, "m", "+y", "+z"}, Case{1, 1, 1, "mm", "+y", "+z"},
                        Case{0.001f, -1, 1, "m", "-y", "+z"}, Case{0.001f, 1, -1, "m", "+y", "-z"},
                        Case{1, -1, -1, "mm", "-y", "-z"}}) {
    const Mesh stored = Stored(b.mesh, c.scale, c.su, c.sf);
    auto f = FindFaceFrame(stored, "b.ply");
    ASSERT_TRUE(f) << f.message();
    EXPECT_EQ(f->units, c.units);
    EXPECT_EQ(f->up, c.up);
    EXPECT_EQ(f->facing, c.facing);
    // Back in head coordinates, to float precision.
    double worst = 0;
    for (size_t i = 0; i < stored.vertices_mm.size(); ++i)
      worst = std::max(worst, static_cast<double>((f->ToHead(stored.vertices_mm[i]) - b.mesh.vertices_mm[i]).norm()));
    EXPECT_LT(worst, 1e-3) << c.units << c.up << c.facing;
    EXPECT_TRUE(f->ToTarget(f->ToHead(stored.vertices_mm[0])).isApprox(stored.vertices_mm[0], 1e-5f));
    // The tip is B's nose tip: on the midline, 15 * 0.92 mm down the face.
    EXPECT_NEAR(f->nose_tip_head.x(), 0, 2);
    EXPECT_NEAR(f->nose_tip_head.y(), 15 * 0.92, 3);
    EXPECT_GT(f->nose_prominence_mm, 10);
    EXPECT_GT(f->profile_asymmetry_mm, 3);
  }
}

TEST(FaceFrame, GivenOptionsAreObeyedAndAShapeThatCannotTellSaysWhatToPass) {
  const sim::NeutralMesh b = PersonB();
  FaceFrameOptions given;
  given.units = "mm";
  given.up = "-y";
  given.facing = "-z";
  auto f = FindFaceFrame(b.mesh, "b.ply", given);  // head coordinates are mm, y down, facing -z
  ASSERT_TRUE(f) << f.message();
  EXPECT_TRUE(f->ToHead(b.mesh.vertices_mm[5]).isApprox(b.mesh.vertices_mm[5]));
  // A flat disc: no nose.
  Mesh disc;
  for (int r = 0; r < 40; ++r)
    for (int c = 0; c < 40; ++c) disc.vertices_mm.emplace_back(c * 0.004f - 0.08f, r * 0.004f - 0.08f, 0);
  disc.faces.emplace_back(0, 1, 40);
  auto flat = FindFaceFrame(disc, "disc.ply");
  ASSERT_FALSE(flat);
  EXPECT_NE(flat.message().find("pass --facing +z or -z"), std::string::npos) << flat.message();
  EXPECT_NE(flat.message().find("disc.ply"), std::string::npos) << flat.message();
  // 20 m across: neither unit.
  Mesh huge = Stored(b.mesh, 0.1f, 1, 1);
  auto big = FindFaceFrame(huge, "huge.ply");
  ASSERT_FALSE(big);
  EXPECT_NE(big.message().find("pass --units mm or m"), std::string::npos) << big.message();
  Mesh empty;
  EXPECT_FALSE(FindFaceFrame(empty, "empty.ply"));
  FaceFrameOptions bad;
  bad.up = "sideways";
  EXPECT_FALSE(FindFaceFrame(b.mesh, "b.ply", bad));
}

}  // namespace
}  // namespace articula::transfer
