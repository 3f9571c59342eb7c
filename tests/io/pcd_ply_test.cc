// PCD and PLY files: headers as PCL and PLY readers expect, data round trip;
// PLY read in all three formats (ascii, both byte orders) with any scalar
// types, skipped properties and elements, polygons as fans, and bad files as
// one error naming the file and where (line or row), never a crash.
#include <algorithm>
#include <cmath>
#include <cstring>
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

std::string WriteFile(const fs::path& dir, const std::string& name, const std::string& bytes) {
  const std::string path = (dir / name).string();
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

// Values in a binary PLY's byte order.
struct BinaryBytes {
  bool big_endian;
  std::string bytes;
  template <typename T>
  BinaryBytes& Put(T v) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if (big_endian) std::reverse(b, b + sizeof(T));  // the tests run on little-endian hosts
    bytes.append(b, sizeof(T));
    return *this;
  }
};

TEST(Ply, AsciiWithDoublesNormalsColourAndAQuad) {
  const fs::path dir = ::articula::testing::TempDir("ply_ascii");
  const std::string path = WriteFile(dir, "quad.ply",
                                     "ply\r\nformat ascii 1.0\ncomment a quad and a triangle, by hand\n"
                                     "element vertex 4\nproperty double x\nproperty double y\nproperty double z\n"
                                     "property float nx\nproperty float ny\nproperty float nz\n"
                                     "property uchar red\nproperty uchar green\nproperty uchar blue\n"
                                     "element face 2\nproperty list uchar int vertex_indices\nend_header\n"
                                     "0 0 400.25 0 0 -1 10 20 31\n"
                                     "1.5e1 0 400 0 0 -1 255 255 255\n"
                                     "\t15 -20.5 +401 0 0 -1 0 0 1 \r\n"
                                     "\n"
                                     "0 -20 400 0 0 -1 100 100 100\n"
                                     "4 0 1 2 3\n3 0 2 3\n");
  auto mesh = ReadPly(path);
  ASSERT_TRUE(mesh) << mesh.message();
  ASSERT_EQ(mesh->VertexCount(), 4);
  EXPECT_EQ(mesh->vertices_mm[0], Eigen::Vector3f(0, 0, 400.25f));
  EXPECT_EQ(mesh->vertices_mm[1], Eigen::Vector3f(15, 0, 400));
  EXPECT_EQ(mesh->vertices_mm[2], Eigen::Vector3f(15, -20.5f, 401));
  EXPECT_EQ(mesh->grey, (std::vector<uint8_t>{20, 255, 0, 100}));  // round(mean(r, g, b))
  ASSERT_EQ(mesh->FaceCount(), 3);                                 // the quad as a fan of two, then the triangle
  EXPECT_EQ(mesh->faces[0], Eigen::Vector3i(0, 1, 2));
  EXPECT_EQ(mesh->faces[1], Eigen::Vector3i(0, 2, 3));
  EXPECT_EQ(mesh->faces[2], Eigen::Vector3i(0, 2, 3));
}

TEST(Ply, FloatColourAndNoColour) {
  const fs::path dir = ::articula::testing::TempDir("ply_colour");
  const std::string header =
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
      "property float z\n";
  auto coloured = ReadPly(WriteFile(dir, "float.ply",
                                    header + "property float red\nproperty float green\n"
                                             "property float blue\nend_header\n"
                                             "0 0 0 1 1 1\n1 0 0 0.2 0.4 0.6\n"));
  ASSERT_TRUE(coloured) << coloured.message();
  EXPECT_EQ(coloured->grey, (std::vector<uint8_t>{255, 102}));
  EXPECT_TRUE(coloured->faces.empty());  // no face element: a point cloud
  auto plain = ReadPly(WriteFile(dir, "plain.ply", header + "end_header\n0 0 0\n1 0 0\n"));
  ASSERT_TRUE(plain) << plain.message();
  EXPECT_EQ(plain->VertexCount(), 2);
  EXPECT_TRUE(plain->grey.empty());
}

TEST(Ply, BigEndianWithSkippedPropertiesAndElements) {
  BinaryBytes b{true, {}};
  b.Put(-1.5f).Put(2.0f).Put(300.0f).Put(int16_t{-7});  // x y z, a short skipped
  b.Put(4.0f).Put(5.0f).Put(6.0f).Put(int16_t{1234});
  b.Put(7.0f).Put(8.0f).Put(9.0f).Put(int16_t{0});
  b.Put(10.0f).Put(11.0f).Put(12.0f).Put(int16_t{-1});
  b.Put(uint8_t{4}).Put(uint32_t{3}).Put(uint32_t{2}).Put(uint32_t{1}).Put(uint32_t{0}).Put(uint8_t{9});  // quad, flags
  b.Put(uint8_t{3}).Put(uint32_t{0}).Put(uint32_t{1}).Put(uint32_t{3}).Put(uint8_t{8});
  b.Put(int32_t{0}).Put(int32_t{1}).Put(uint8_t{2}).Put(0.5).Put(0.25);  // an edge; a material with a list
  const std::string bytes =
      "ply\nformat binary_big_endian 1.0\nelement vertex 4\nproperty float x\n"
      "property float32 y\nproperty float z\nproperty int16 quality\n"
      "element face 2\nproperty list uint8 uint32 vertex_index\nproperty uchar flags\n"
      "element edge 1\nproperty int vertex1\nproperty int32 vertex2\n"
      "element material 1\nproperty list uchar double weights\nend_header\n" +
      b.bytes;
  const fs::path dir = ::articula::testing::TempDir("ply_be");
  auto mesh = ReadPly(WriteFile(dir, "be.ply", bytes));
  ASSERT_TRUE(mesh) << mesh.message();
  ASSERT_EQ(mesh->VertexCount(), 4);
  EXPECT_EQ(mesh->vertices_mm[0], Eigen::Vector3f(-1.5f, 2, 300));
  EXPECT_EQ(mesh->vertices_mm[3], Eigen::Vector3f(10, 11, 12));
  EXPECT_TRUE(mesh->grey.empty());
  ASSERT_EQ(mesh->FaceCount(), 3);
  EXPECT_EQ(mesh->faces[0], Eigen::Vector3i(3, 2, 1));
  EXPECT_EQ(mesh->faces[1], Eigen::Vector3i(3, 1, 0));
  EXPECT_EQ(mesh->faces[2], Eigen::Vector3i(0, 1, 3));

  // The same mesh little endian, with an int8 count and int16 indices.
  BinaryBytes l{false, {}};
  for (float v : {-1.5f, 2.0f, 300.0f, 4.0f, 5.0f, 6.0f, 7.0f, 8.0f, 9.0f}) l.Put(v);
  l.Put(int8_t{3}).Put(int16_t{0}).Put(int16_t{1}).Put(int16_t{2});
  auto little = ReadPly(WriteFile(dir, "le.ply",
                                  "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
                                  "property float y\nproperty float z\nelement face 1\n"
                                  "property list char short vertex_indices\nend_header\n" +
                                      l.bytes));
  ASSERT_TRUE(little) << little.message();
  EXPECT_EQ(little->vertices_mm[2], Eigen::Vector3f(7, 8, 9));
  ASSERT_EQ(little->FaceCount(), 1);
  EXPECT_EQ(little->faces[0], Eigen::Vector3i(0, 1, 2));
}

TEST(Ply, AsciiSkipsOtherElements) {
  const fs::path dir = ::articula::testing::TempDir("ply_edge");
  auto mesh = ReadPly(WriteFile(dir, "edge.ply",
                                "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                "property float z\nelement edge 2\nproperty int vertex1\nproperty int vertex2\n"
                                "element face 1\nproperty list uchar uint vertex_indices\nend_header\n"
                                "0 0 0\n1 0 0\n0 1 0\n0 1\n1 2\n3 2 1 0\n"));
  ASSERT_TRUE(mesh) << mesh.message();
  EXPECT_EQ(mesh->VertexCount(), 3);
  ASSERT_EQ(mesh->FaceCount(), 1);
  EXPECT_EQ(mesh->faces[0], Eigen::Vector3i(2, 1, 0));
}

TEST(Ply, BadFilesAreOneErrorNamingFileAndPlace) {
  const std::string ascii =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  BinaryBytes b{false, {}};
  for (int i = 0; i < 9; ++i) b.Put(float(i));
  b.Put(uint8_t{3}).Put(int32_t{0}).Put(int32_t{1}).Put(int32_t{2});
  const std::string binary_header =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
      "property float y\nproperty float z\nelement face 1\n"
      "property list uchar int vertex_indices\nend_header\n";
  struct Case {
    std::string name, bytes, message;
  };
  const std::vector<Case> cases = {
      {"ascii_short.ply", ascii + "0 0 0\n1 0 0\n", "truncated"},
      {"ascii_range.ply", ascii + "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n",
       "ascii_range.ply:13: face 0 of 1: corner index 3 is out of range"},
      {"ascii_token.ply", ascii + "0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n",
       "ascii_token.ply:11: vertex 1 of 3: 'zero' is not a number"},
      {"ascii_int.ply", ascii + "0 0 0\n1 0 0\n0 1 0\n3 0 1.5 2\n", "'1.5' is not a valid int"},
      {"ascii_two.ply", ascii + "0 0 0\n1 0 0\n0 1 0\n2 0 1\n", "at least 3 corners"},
      {"ascii_few.ply", ascii + "0 0 0\n1 0\n0 1 0\n3 0 1 2\n",
       "ascii_few.ply:11: vertex 1 of 3: the line ends before property z"},
      {"ascii_many.ply", ascii + "0 0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "more values"},
      {"ascii_nan.ply", ascii + "0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n", "finite"},
      {"binary_cut.ply", binary_header + b.bytes.substr(0, b.bytes.size() - 2),
       "binary_cut.ply: face 0 of 1: the file ends inside property vertex_indices (int, truncated)"},
      {"binary_range.ply", binary_header + b.bytes.substr(0, b.bytes.size() - 4) + std::string("\xff\xff\xff\xff", 4),
       "corner index -1 is out of range"},
      {"huge.ply",
       "ply\nformat binary_little_endian 1.0\nelement vertex 2147483648\nproperty float x\n"
       "property float y\nproperty float z\nend_header\n" +
           std::string(1000, '\0'),
       "declares 2147483648 vertex rows of at least 12 bytes, but only 1000 bytes"},
      {"huge_ascii.ply",
       "ply\nformat ascii 1.0\nelement vertex 1000000000\nproperty float x\nproperty float y\n"
       "property float z\nend_header\n0 0 0\n",
       "declares 1000000000 vertex rows"},
      {"type.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty int64 x\nend_header\n",
       "type.ply:4: unsupported property type 'int64'"},
      {"format.ply", "ply\nformat binary_middle_endian 1.0\nend_header\n",
       "format.ply:2: format 'binary_middle_endian'"},
      {"noxyz.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n0\n", "x, y and z"},
      {"header.ply", "ply\nformat ascii 1.0\nelement vertex 1\n", "no end_header"},
      {"text.ply", "hello\n", "not a PLY file"},
  };
  const fs::path dir = ::articula::testing::TempDir("ply_bad");
  for (const Case& c : cases) {
    auto mesh = ReadPly(WriteFile(dir, c.name, c.bytes));
    ASSERT_FALSE(mesh) << c.name;
    EXPECT_NE(mesh.message().find(c.name), std::string::npos) << mesh.message();
    EXPECT_NE(mesh.message().find(c.message), std::string::npos) << mesh.message();
    EXPECT_EQ(mesh.message().find('\n'), std::string::npos) << mesh.message();
  }
  EXPECT_FALSE(ReadPly((dir / "missing.ply").string()));
}

// Every prefix of a valid file, and the file with each byte changed, is an
// error or a consistent mesh: never a crash or a read past the data.
TEST(Ply, CutOrCorruptedFilesNeverCrash) {
  Mesh mesh;
  mesh::BuildGridMesh(Small(), mesh::GridMeshOptions(), &mesh);
  const fs::path dir = ::articula::testing::TempDir("ply_cut");
  std::string ascii =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nproperty uchar red\nelement face 1\nproperty list uchar int vertex_indices\n"
      "end_header\n0 0 0 1\n1 0 0 2\n0 1 0 3\n3 0 1 2\n";
  for (const std::string& whole : {EncodePly(mesh), ascii}) {
    for (size_t n = 0; n < whole.size(); ++n) {
      auto cut = ReadPly(WriteFile(dir, "cut.ply", whole.substr(0, n)));
      // Only the final newline of the ascii file may go.
      if (cut) {
        EXPECT_TRUE(n + 1 == whole.size() && whole[n] == '\n') << n;
      }
    }
    for (size_t i = 0; i < whole.size(); ++i) {
      std::string bad = whole;
      bad[i] = static_cast<char>(bad[i] ^ 0x5a);
      auto m = ReadPly(WriteFile(dir, "bad.ply", bad));
      if (!m) continue;
      EXPECT_TRUE(m->grey.empty() || m->grey.size() == m->vertices_mm.size());
      for (const Eigen::Vector3i& f : m->faces) EXPECT_TRUE(f.minCoeff() >= 0 && f.maxCoeff() < m->VertexCount()) << i;
    }
  }
}

}  // namespace
}  // namespace articula::io
