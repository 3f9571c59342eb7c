// The mesh stage: each depth field's grid mesh (pipeline/mesh/grid_mesh.h),
// at full resolution or decimated to every step-th pixel of every step-th
// row (a mesh for a remote viewer need not carry 300k vertices). Buffers are
// kept from frame to frame: no allocation once they have grown.
#pragma once

#include <string>

#include "pipeline/core/depth_field.h"
#include "pipeline/core/mesh.h"
#include "pipeline/mesh/grid_mesh.h"

namespace articula::daemon {

struct MeshStageOptions {
  int step = 1;  // 1..16
  // A decimated cell spans `step` pixels, so its depth range threshold
  // scales with it: the grid mesh's max_depth_jump_mm times step.
  mesh::GridMeshOptions mesh;
  bool IsValid(std::string* error) const;
};

class MeshStage {
 public:
  explicit MeshStage(const MeshStageOptions& options) : options_(options) {}
  const Mesh& Build(const DepthField& depth);
  // Builds the largest mesh a field of `size` gives (every pixel valid), so
  // that its buffers never grow while the daemon runs.
  void WarmUp(cv::Size size);
  int step() const { return options_.step; }

 private:
  MeshStageOptions options_;
  DepthField decimated_;
  Mesh mesh_;
  mesh::GridMeshScratch scratch_;
};

}  // namespace articula::daemon
