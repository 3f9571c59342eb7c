// The grid mesh: two triangles per fully valid cell, none across depth jumps,
// facing the camera.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "pipeline/mesh/grid_mesh.h"

namespace articula::mesh {
namespace {

DepthField Plane(int w, int h, float z) {
  DepthField d;
  d.points_mm.create(h, w);
  d.valid = cv::Mat1b(h, w, uint8_t{255});
  d.texture = cv::Mat1b(h, w, uint8_t{77});
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) d.points_mm(y, x) = cv::Vec3f(x * 0.5f, y * 0.5f, z);
  return d;
}

TEST(GridMesh, TwoTrianglesPerValidCell) {
  Mesh m;
  BuildGridMesh(Plane(5, 4, 500), GridMeshOptions(), &m);
  EXPECT_EQ(m.VertexCount(), 20);
  EXPECT_EQ(m.FaceCount(), 2 * 4 * 3);
  EXPECT_EQ(m.grey[7], 77);
  EXPECT_EQ(m.VertexMatrix().rows(), 20);
  EXPECT_FLOAT_EQ(m.VertexMatrix()(7, 0), 1.0f);  // pixel (2, 1) at x = 2 * 0.5 mm
  EXPECT_EQ(m.FaceMatrix()(0, 1), 5);             // first face: top-left, bottom-left (0, 1), top-right
}

TEST(GridMesh, InvalidPixelRemovesItsCellsAndVertex) {
  DepthField d = Plane(5, 4, 500);
  d.valid(1, 2) = 0;
  Mesh m;
  BuildGridMesh(d, GridMeshOptions(), &m);
  EXPECT_EQ(m.VertexCount(), 19);
  EXPECT_EQ(m.FaceCount(), 2 * (12 - 4));
  for (int64_t f = 0; f < m.FaceCount(); ++f)
    for (int k = 0; k < 3; ++k) ASSERT_LT(m.faces[f][k], m.VertexCount());
}

TEST(GridMesh, DepthJumpsAreNotBridged) {
  DepthField d = Plane(6, 3, 500);
  for (int y = 0; y < 3; ++y)
    for (int x = 3; x < 6; ++x) d.points_mm(y, x)[2] = 510;  // a 10 mm step between columns 2 and 3
  GridMeshOptions o;
  o.max_depth_jump_mm = 3.0;
  Mesh m;
  BuildGridMesh(d, o, &m);
  EXPECT_EQ(m.FaceCount(), 2 * (5 - 1) * 2);
  o.max_depth_jump_mm = 20.0;
  BuildGridMesh(d, o, &m);
  EXPECT_EQ(m.FaceCount(), 2 * 5 * 2);
}

TEST(GridMesh, TrianglesFaceTheCamera) {
  Mesh m;
  BuildGridMesh(Plane(4, 4, 500), GridMeshOptions(), &m);
  for (int64_t f = 0; f < m.FaceCount(); ++f) {
    const Eigen::Vector3f a = m.vertices_mm[m.faces[f][0]], b = m.vertices_mm[m.faces[f][1]],
                          c = m.vertices_mm[m.faces[f][2]];
    EXPECT_LT((b - a).cross(c - a).z(), 0.0f) << "face " << f;  // normal toward the camera at the origin
  }
}

}  // namespace
}  // namespace articula::mesh
