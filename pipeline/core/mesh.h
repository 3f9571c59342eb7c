// A triangle mesh as plain matrices (libigl style):
//   vertices_mm  #V by 3, camera coordinates in mm
//   grey         #V grey values
//   faces        #F by 3 vertex indices, counter-clockwise seen from the camera
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace articula {

struct Mesh {
  Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor> vertices_mm;
  std::vector<uint8_t> grey;
  Eigen::Matrix<int32_t, Eigen::Dynamic, 3, Eigen::RowMajor> faces;

  int64_t VertexCount() const { return vertices_mm.rows(); }
  int64_t FaceCount() const { return faces.rows(); }
};

}  // namespace articula
