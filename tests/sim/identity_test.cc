// Another person for the virtual rig: the head model's identity scales its
// proportions (face, nose, lips, jaw) and leaves the articulation in mm; its
// neutral face exports as a mesh of unrelated topology whose vertices know
// their material points; bad identity specs are one error naming the field.
#include <cmath>

#include <gtest/gtest.h>

#include "pipeline/sim/head_model.h"
#include "pipeline/sim/neutral_mesh.h"

namespace articula::sim {
namespace {

Identity PersonB() { return Identity::PersonB(); }

TEST(Identity, ParsesNamedScalesAndRefusesTheRest) {
  auto b = Identity::Parse("face_width=1.1,face_length=0.92,nose=1.25,lip_thickness=1.3,jaw_width=1.15");
  ASSERT_TRUE(b) << b.message();
  EXPECT_DOUBLE_EQ(b->face_width, 1.1);
  EXPECT_DOUBLE_EQ(b->jaw_width, 1.15);
  EXPECT_FALSE(b->IsDefault());
  auto partial = Identity::Parse("nose=0.8");
  ASSERT_TRUE(partial);
  EXPECT_DOUBLE_EQ(partial->face_width, 1);
  EXPECT_TRUE(Identity().IsDefault());
  for (const char* bad : {"ears=1.1", "nose", "nose=big", "nose=1.5", "face_width=0.5", "nose=nan"}) {
    auto r = Identity::Parse(bad);
    EXPECT_FALSE(r) << bad;
    if (!r) {
      EXPECT_NE(r.message().find("identity"), std::string::npos) << r.message();
    }
  }
  auto named = Identity::Parse("B");
  ASSERT_TRUE(named);
  EXPECT_DOUBLE_EQ(named->nose, 1.25);
  auto round_trip = Identity::Parse(PersonB().ToString());
  ASSERT_TRUE(round_trip);
  EXPECT_DOUBLE_EQ(round_trip->lip_thickness, 1.3);
}

TEST(Identity, ScalesTheFaceNoseLipsAndJawButNotTheArticulation) {
  const HeadModel a, b(PersonB());
  EXPECT_DOUBLE_EQ(a.half_width(), HeadModel::kHalfWidth);
  EXPECT_DOUBLE_EQ(b.half_width(), 77);
  EXPECT_DOUBLE_EQ(b.half_height(), 92);
  EXPECT_DOUBLE_EQ(b.mouth_y(), 46);
  const HeadPose neutral;
  EXPECT_DOUBLE_EQ(a.Mouth(neutral).width_mm, 50);
  EXPECT_DOUBLE_EQ(b.Mouth(neutral).width_mm, 55);
  // The face's edge: A's ends where B's (10% wider) still goes on.
  EXPECT_FALSE(std::isfinite(a.NeutralDepthAt(72, 0)));
  EXPECT_TRUE(std::isfinite(b.NeutralDepthAt(72, 0)));
  // The nose tip stands out of the cheek plane 1.25 times as far (its
  // ridge is 20 mm high on A); the face's own curve differs a little.
  const auto nose = [](const HeadModel& h) {
    const double y = h.mouth_y() * 0.3;  // the tip, 15 mm on A
    return h.NeutralDepthAt(25 * h.identity().face_width, y) - h.NeutralDepthAt(0, y);
  };
  EXPECT_NEAR(nose(b) / nose(a), 1.25, 0.1);
  // The same articulation opens both mouths by the same millimetres.
  HeadPose open;
  open.articulation.jaw_open_mm = 10;
  EXPECT_DOUBLE_EQ(a.Mouth(open).aperture_mm(), b.Mouth(open).aperture_mm());
  const cv::Vec3d a_lip = a.SkinToHead({0, a.mouth_y() + 0.01}, open) - a.SkinToHead({0, a.mouth_y() + 0.01}, neutral);
  const cv::Vec3d b_lip = b.SkinToHead({0, b.mouth_y() + 0.01}, open) - b.SkinToHead({0, b.mouth_y() + 0.01}, neutral);
  EXPECT_NEAR(a_lip[1], b_lip[1], 1e-5);  // 0.01 mm below the line, where the lip reach differs
  // The jaw hinges further out on B (jaw_width 1.15 of a 1.1 wider face):
  // 65 mm out A's jaw barely drops (1 mm of 9), B's still does (7.5 mm).
  const auto drop = [&](const HeadModel& h) {
    return h.SkinToHead({65, h.mouth_y() + 30}, open)[1] - h.SkinToHead({65, h.mouth_y() + 30}, neutral)[1];
  };
  EXPECT_GT(drop(b), 2 * drop(a));
}

TEST(NeutralMesh, IsItsOwnTopologyWithClosedLipsAndKnowsItsMaterialPoints) {
  const HeadModel b(PersonB());
  auto face = MakeNeutralMesh(b);
  ASSERT_TRUE(face) << face.message();
  const Mesh& m = face->mesh;
  ASSERT_EQ(m.vertices_mm.size(), face->material.size());
  EXPECT_GT(m.vertices_mm.size(), 6000u);
  EXPECT_GT(m.faces.size(), 1.8 * static_cast<double>(m.vertices_mm.size()));
  const HeadPose neutral;
  double worst = 0;
  for (size_t i = 0; i < m.vertices_mm.size(); ++i) {
    const cv::Vec3d p = b.SkinToHead(face->material[i], neutral);
    worst = std::max(worst, cv::norm(p - cv::Vec3d(m.vertices_mm[i].x(), m.vertices_mm[i].y(), m.vertices_mm[i].z())));
    // Not in an eye opening: the eyes are left out.
    const SurfacePoint s = b.At(face->material[i][0], face->material[i][1], neutral);
    EXPECT_TRUE(s.material == Material::kSkin || s.material == Material::kLip || s.material == Material::kMarker) << i;
  }
  EXPECT_LT(worst, 1e-3);  // float storage of ~100 mm coordinates
  // The lips touch: triangles join the upper and the lower lip across the
  // mouth line, one connected surface (as a neutral template has it).
  int across = 0;
  double longest = 0;
  for (const Eigen::Vector3i& f : m.faces) {
    bool above = false, below = false;
    for (int k = 0; k < 3; ++k) {
      const cv::Vec2d x = face->material[static_cast<size_t>(f[k])];
      if (std::abs(x[0]) < 15) (x[1] <= b.mouth_y() ? above : below) = true;
      const cv::Vec2d y = face->material[static_cast<size_t>(f[(k + 1) % 3])];
      longest = std::max(longest, cv::norm(x - y));
    }
    across += above && below ? 1 : 0;
  }
  EXPECT_GT(across, 10);
  EXPECT_LE(longest, 2.5 * NeutralMeshOptions().spacing_mm);
  // A template's convention: metres, y up, facing +z, and back.
  const Eigen::Vector3f p(10, -20, 30);
  EXPECT_TRUE(HeadToTemplate(p).isApprox(Eigen::Vector3f(0.01f, 0.02f, -0.03f)));
  EXPECT_TRUE(TemplateToHead(HeadToTemplate(p)).isApprox(p));
}

TEST(NeutralMesh, RefusesBadOptions) {
  NeutralMeshOptions bad;
  bad.spacing_mm = 0;
  EXPECT_FALSE(MakeNeutralMesh(HeadModel(), bad));
}

}  // namespace
}  // namespace articula::sim
