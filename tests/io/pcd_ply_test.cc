// PCD and PLY files: headers as PCL and PLY readers expect, data round trip.
#include <cmath>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "pipeline/io/pcd.h"
#include "pipeline/io/ply.h"
#include "pipeline/mesh/grid_mesh.h"
#include "tests/support/test_data.h"

namespace articula::io {
namespace {
namespace fs = std::filesystem;

DepthField Small() {
  DepthField d;
  d.points_mm.create(2, 3);
  d.valid = cv::Mat1b(2, 3, uint8_t{255});
  d.texture.create(2, 3);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 3; ++x) {
      d.points_mm(y, x) = cv::Vec3f(x - 1.0f, y - 0.5f, 400.0f + 0.1f * x + 0.2f * y);
      d.texture(y, x) = static_cast<uint8_t>(10 * (x + 3 * y));
    }
  d.valid(1, 2) = 0;
  return d;
}

TEST(Pcd, OrganizedBinaryWithNanForInvalid) {
  const std::string bytes = EncodePcd(Small());
  const std::string header = bytes.substr(0, bytes.find("DATA binary\n") + 12);
  EXPECT_NE(header.find("VERSION 0.7\n"), std::string::npos);
  EXPECT_NE(header.find("FIELDS x y z intensity\n"), std::string::npos);
  EXPECT_NE(header.find("SIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\n"), std::string::npos);
  EXPECT_NE(header.find("WIDTH 3\nHEIGHT 2\n"), std::string::npos);
  EXPECT_NE(header.find("POINTS 6\n"), std::string::npos);
  EXPECT_EQ(bytes.size(), header.size() + 6 * 16);

  const fs::path dir = ::articula::testing::TempDir("pcd");
  const std::string path = (dir / "small.pcd").string();
  ASSERT_TRUE(WritePcd(Small(), path));
  auto cloud = ReadPcd(path);
  ASSERT_TRUE(cloud) << cloud.message();
  ASSERT_EQ(cloud->points_mm.size(), cv::Size(3, 2));
  EXPECT_FLOAT_EQ(cloud->points_mm(1, 1)[2], 400.0f + 0.1f + 0.2f);
  EXPECT_FLOAT_EQ(cloud->intensity(1, 1), 40.0f);
  EXPECT_TRUE(std::isnan(cloud->points_mm(1, 2)[0]));
  EXPECT_FLOAT_EQ(cloud->intensity(1, 2), 50.0f);  // grey kept for viewing
}

TEST(Pcd, MalformedFilesGiveAnError) {
  const fs::path dir = ::articula::testing::TempDir("pcd_bad");
  const std::string path = (dir / "bad.pcd").string();
  std::ofstream(path) << "VERSION 0.7\nFIELDS x y z\nSIZE four 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 1\nDATA binary\n";
  auto cloud = ReadPcd(path);
  ASSERT_FALSE(cloud);
  EXPECT_NE(cloud.message().find("malformed PCD"), std::string::npos) << cloud.message();
  std::ofstream(path) << "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 1\nDATA binary\n1234";
  cloud = ReadPcd(path);
  ASSERT_FALSE(cloud);
  EXPECT_NE(cloud.message().find("truncated"), std::string::npos) << cloud.message();
}

TEST(Ply, BinaryMeshRoundTrip) {
  Mesh mesh;
  mesh::BuildGridMesh(Small(), mesh::GridMeshOptions(), &mesh);
  ASSERT_EQ(mesh.VertexCount(), 5);
  ASSERT_EQ(mesh.FaceCount(), 2);  // only the left cell has four valid corners
  const std::string bytes = EncodePly(mesh);
  EXPECT_EQ(bytes.rfind("ply\nformat binary_little_endian 1.0\n", 0), 0u);
  EXPECT_NE(bytes.find("element vertex 5\n"), std::string::npos);
  EXPECT_NE(bytes.find("element face 2\nproperty list uchar int vertex_indices\nend_header\n"), std::string::npos);

  const fs::path dir = ::articula::testing::TempDir("ply");
  const std::string path = (dir / "small.ply").string();
  ASSERT_TRUE(WritePly(mesh, path));
  auto back = ReadPly(path);
  ASSERT_TRUE(back) << back.message();
  EXPECT_EQ(back->VertexCount(), 5);
  EXPECT_EQ(back->FaceCount(), 2);
  EXPECT_TRUE(back->VertexMatrix().isApprox(mesh.VertexMatrix()));
  EXPECT_EQ(back->FaceMatrix(), mesh.FaceMatrix());
  EXPECT_EQ(back->grey, mesh.grey);
}

}  // namespace
}  // namespace articula::io
