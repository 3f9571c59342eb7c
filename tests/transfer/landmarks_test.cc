// Landmarks: the file (every entry optional, errors naming the entry) and
// the checks against the shape, on the rig's second person whose nose tip,
// mouth corners and chin are known from its head model.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "pipeline/sim/head_model.h"
#include "pipeline/sim/neutral_mesh.h"
#include "pipeline/transfer/landmarks.h"
#include "tests/support/test_data.h"

namespace articula::transfer {
namespace {

namespace fs = std::filesystem;

Expected<FaceLandmarks> ReadText(const std::string& text) {
  const fs::path path = testing::TempDir("landmarks_test") / "l.json";
  std::ofstream(path) << text;
  return ReadLandmarks(path.string());
}

TEST(Landmarks, ReadsAnyOfTheThreeAndNamesWhatIsWrong) {
  auto all = ReadText(R"({"nose_tip": [0, -0.01, 0.02], "mouth_corners": [[-0.02, -0.04, 0], [0.02, -0.04, 0]], "chin": [0, -0.08, 0]})");
  ASSERT_TRUE(all) << all.message();
  ASSERT_TRUE(all->nose_tip && all->chin);
  EXPECT_FLOAT_EQ(all->nose_tip->z(), 0.02f);
  ASSERT_EQ(all->mouth_corners.size(), 2u);
  EXPECT_FLOAT_EQ(all->mouth_corners[1].x(), 0.02f);
  auto back = ReadText(LandmarksJson(*all));  // what the transfer writes, it reads
  ASSERT_TRUE(back) << back.message();
  EXPECT_FLOAT_EQ(back->chin->y(), -0.08f);
  auto tip_only = ReadText(R"({"nose_tip": [1, 2, 3]})");
  ASSERT_TRUE(tip_only) << tip_only.message();
  EXPECT_FALSE(tip_only->chin);
  EXPECT_TRUE(tip_only->mouth_corners.empty());
  const auto error = [](const std::string& text, const std::string& needle) {
    auto r = ReadText(text);
    ASSERT_FALSE(r) << text;
    EXPECT_NE(r.message().find(needle), std::string::npos) << r.message();
  };
  error("nose tip", "not JSON");
  error("[1, 2, 3]", "expected a JSON object");
  error("{}", "no landmarks");
  error(R"({"nose": [1, 2, 3]})", "nose: unknown landmark");
  error(R"({"nose_tip": [1, 2]})", "nose_tip: expected a point");
  error(R"({"nose_tip": [1, "a", 3]})", "nose_tip: expected a point [x, y, z] of numbers");
  error(R"({"mouth_corners": [[1, 2, 3]]})", "mouth_corners: expected two points");
}

class LandmarkCheck : public ::testing::Test {
 protected:
  LandmarkCheck() : head_(sim::Identity::PersonB()) {
    face_ = sim::MakeNeutralMesh(head_)->mesh;  // head coordinates
    const auto surface = [&](double x, double y) {
      const float z = static_cast<float>(head_.NeutralDepthAt(x, y));
      return Eigen::Vector3f(static_cast<float>(x), static_cast<float>(y), z);
    };
    // The tip: the face's most prominent point on the midline above the mouth.
    float best = 1e9f;
    for (const Eigen::Vector3f& v : face_.vertices_mm)
      if (std::abs(v.x()) < 3 && v.y() < head_.mouth_y() - 10 && v.z() < best) {
        best = v.z();
        truth_.nose_tip = v;
      }
    const double corner = head_.mouth_width() / 2;
    truth_.mouth_corners = {surface(-corner, head_.mouth_y()), surface(corner, head_.mouth_y())};
    truth_.chin = surface(0, head_.mouth_y() + 30);
  }
  Status Check(const FaceLandmarks& l) { return CheckLandmarks(face_, l, "B.ply"); }
  sim::HeadModel head_;
  Mesh face_;
  FaceLandmarks truth_;
};

TEST_F(LandmarkCheck, TheTrueOnesPassAndContradictionsAreNamed) {
  ASSERT_TRUE(Check(truth_)) << Check(truth_).message();
  const auto refused = [&](FaceLandmarks l, const std::string& needle) {
    const Status s = Check(l);
    ASSERT_FALSE(s);
    EXPECT_NE(s.message().find("B.ply"), std::string::npos) << s.message();
    EXPECT_NE(s.message().find(needle), std::string::npos) << s.message();
  };
  FaceLandmarks l = truth_;
  l.nose_tip = *truth_.nose_tip + Eigen::Vector3f(0, 0, -20);  // 20 mm in front of the face
  refused(l, "nose_tip is 2");
  l = truth_;
  l.nose_tip = truth_.mouth_corners[1] + Eigen::Vector3f(0, -20, 0);  // on the cheek
  l.nose_tip->z() = static_cast<float>(head_.NeutralDepthAt(l.nose_tip->x(), l.nose_tip->y()));
  refused(l, "nose_tip is not a tip");
  l = truth_;
  std::swap(l.mouth_corners[1], *l.chin);  // one corner on the chin, the other on the right
  l.mouth_corners[0].x() = 20;
  l.mouth_corners[0].z() = static_cast<float>(head_.NeutralDepthAt(20, l.mouth_corners[0].y()));
  refused(l, "not either side of the nose tip");
  l = truth_;
  for (Eigen::Vector3f& c : l.mouth_corners) {  // the "corners" beside the eyes
    c.y() = truth_.nose_tip->y() - 20;
    c.z() = static_cast<float>(head_.NeutralDepthAt(c.x(), c.y()));
  }
  l.chin.reset();
  refused(l, "not below the nose tip");
  l = truth_;
  l.chin = l.nose_tip;  // on the surface, above the mouth
  refused(l, "chin is not below the mouth corners");
}

}  // namespace
}  // namespace articula::transfer
