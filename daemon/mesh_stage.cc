#include "daemon/mesh_stage.h"

namespace articula::daemon {

bool MeshStageOptions::IsValid(std::string* error) const {
  if (step < 1 || step > 16) {
    *error = "mesh step must be 1..16, got " + std::to_string(step);
    return false;
  }
  return mesh.IsValid(error);
}

void MeshStage::WarmUp(cv::Size size) {
  DepthField plane;
  plane.points_mm.create(size);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) plane.points_mm(y, x) = cv::Vec3f(static_cast<float>(x), static_cast<float>(y), 500.f);
  plane.valid = cv::Mat1b(size, 255);
  plane.texture = cv::Mat1b(size, 0);
  Build(plane);
}

const Mesh& MeshStage::Build(const DepthField& depth) {
  const int s = options_.step;
  if (s == 1) {
    mesh::BuildGridMesh(depth, options_.mesh, &mesh_, &scratch_);
    return mesh_;
  }
  // Every s-th pixel: a plain strided copy of the three maps meshing reads.
  const int w = (depth.width() + s - 1) / s, h = (depth.height() + s - 1) / s;
  decimated_.points_mm.create(h, w);
  decimated_.texture.create(h, w);
  decimated_.valid.create(h, w);
  const bool texture = !depth.texture.empty();
  for (int y = 0; y < h; ++y) {
    const cv::Vec3f* p = depth.points_mm.ptr<cv::Vec3f>(y * s);
    const uint8_t* v = depth.valid.ptr<uint8_t>(y * s);
    const uint8_t* t = texture ? depth.texture.ptr<uint8_t>(y * s) : nullptr;
    cv::Vec3f* dp = decimated_.points_mm.ptr<cv::Vec3f>(y);
    uint8_t* dv = decimated_.valid.ptr<uint8_t>(y);
    uint8_t* dt = decimated_.texture.ptr<uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      dp[x] = p[x * s];
      dv[x] = v[x * s];
      dt[x] = t ? t[x * s] : 0;
    }
  }
  mesh::GridMeshOptions o = options_.mesh;
  o.max_depth_jump_mm *= s;
  mesh::BuildGridMesh(decimated_, o, &mesh_, &scratch_);
  return mesh_;
}

}  // namespace articula::daemon
