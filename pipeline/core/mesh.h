// A triangle mesh as plain arrays (libigl style, viewable as matrices):
//   vertices_mm  #V points, camera coordinates in mm
//   grey         #V grey values
//   faces        #F vertex index triples, counter-clockwise seen from the camera
// Storage is std::vector so a mesh rebuilt every frame keeps its capacity
// (no allocation, no page faults in the steady state); VertexMatrix() and
// FaceMatrix() view it as #V x 3 and #F x 3 Eigen matrices without copying.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace articula {

struct Mesh {
  std::vector<Eigen::Vector3f> vertices_mm;
  std::vector<uint8_t> grey;
  std::vector<Eigen::Vector3i> faces;

  int64_t VertexCount() const { return static_cast<int64_t>(vertices_mm.size()); }
  int64_t FaceCount() const { return static_cast<int64_t>(faces.size()); }

  using ConstMatrixX3f = Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>>;
  using ConstMatrixX3i = Eigen::Map<const Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>>;
  ConstMatrixX3f VertexMatrix() const { return ConstMatrixX3f(vertices_mm.data()->data(), VertexCount(), 3); }
  ConstMatrixX3i FaceMatrix() const { return ConstMatrixX3i(faces.data()->data(), FaceCount(), 3); }
};

static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float), "vertices must be packed");
static_assert(sizeof(Eigen::Vector3i) == 3 * sizeof(int), "faces must be packed");

}  // namespace articula
