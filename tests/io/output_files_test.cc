// Outputs chosen by extension, all or nothing.
#include <gtest/gtest.h>

#include "pipeline/io/output_files.h"
#include "pipeline/io/surface_picture.h"
#include "tests/support/test_data.h"

namespace articula::io {
namespace {
namespace fs = std::filesystem;

DepthField Sphere() {
  DepthField d;
  const int w = 64, h = 48;
  d.points_mm.create(h, w);
  d.valid = cv::Mat1b(h, w, uint8_t{0});
  d.texture = cv::Mat1b(h, w, uint8_t{180});
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float dx = (x - 32) * 1.0f, dy = (y - 24) * 1.0f;
      const float r2 = 400 - dx * dx - dy * dy;
      d.points_mm(y, x) = cv::Vec3f(dx, dy, r2 > 0 ? 500 - std::sqrt(r2) : NAN);
      d.valid(y, x) = r2 > 0 ? 255 : 0;
    }
  return d;
}

size_t CountFiles(const fs::path& dir) {
  size_t n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}

TEST(OutputFiles, WritesEachTypeByExtension) {
  const fs::path dir = ::articula::testing::TempDir("outputs");
  const std::vector<std::string> paths = {(dir / "a.pcd").string(), (dir / "a.ply").string(), (dir / "a.PNG").string()};
  ASSERT_TRUE(WriteOutputs(Sphere(), mesh::GridMeshOptions(), paths));
  for (const auto& p : paths) EXPECT_GT(fs::file_size(p), 100u) << p;
  EXPECT_EQ(CountFiles(dir), 3u);  // no temporaries left
}

TEST(OutputFiles, BadPathWritesNothing) {
  const fs::path dir = ::articula::testing::TempDir("outputs_bad");
  Status s = WriteOutputs(Sphere(), mesh::GridMeshOptions(), {(dir / "a.pcd").string(), (dir / "a.obj").string()});
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("expected .pcd, .ply or .png"), std::string::npos) << s.message();
  s = WriteOutputs(Sphere(), mesh::GridMeshOptions(), {(dir / "a.pcd").string(), (dir / "no" / "a.ply").string()});
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("does not exist"), std::string::npos) << s.message();
  EXPECT_EQ(CountFiles(dir), 0u);
}

TEST(SurfacePicture, ShadesTheSurfaceAndMarksInvalid) {
  const cv::Mat3b pic = RenderSurfacePicture(Sphere());
  ASSERT_EQ(pic.size(), cv::Size(64, 48));
  const cv::Vec3b background = pic(0, 0);
  // The sphere's upper-left faces the light (from upper left): brighter than its lower right.
  const cv::Vec3b lit = pic(24 - 8, 32 - 8), dark = pic(24 + 8, 32 + 8);
  EXPECT_GT(lit[2], dark[2] + 40);
  EXPECT_NE(lit, background);
}

}  // namespace
}  // namespace articula::io
