// A triangle mesh from the organized depth grid: every valid pixel is a vertex,
// every 2x2 cell whose four corners are valid gives two triangles, unless the
// depth range over the cell exceeds max_depth_jump_mm (a discontinuity, not a
// surface: the triangles would bridge an occlusion or a mouth opening).
#pragma once

#include <cstdint>
#include <vector>

#include "pipeline/core/depth_field.h"
#include "pipeline/core/mesh.h"
#include "pipeline/core/status.h"

namespace articula::mesh {

struct GridMeshOptions {
  // A surface at 75 degrees to the view seen at 0.25-0.5 mm per pixel changes
  // depth by 1.4 mm over a cell diagonal; 3 mm keeps such slopes and drops
  // real steps (lips over teeth, nose over cheek edges are 5+ mm).
  double max_depth_jump_mm = 3.0;
  bool IsValid(std::string* error) const;
};

// Builds into *mesh, reusing its storage. Row-parallel. Vertices are the
// valid pixels in row-major order (so pixel -> vertex is a prefix count of the
// valid mask); faces are ordered by cell, (top-left, bottom-left, top-right) then (top-right, bottom-left,
// bottom-right), counter-clockwise as seen from the camera.
void BuildGridMesh(const DepthField& depth, const GridMeshOptions& options, Mesh* mesh);

// The per-row counts the build needs, kept by a caller that meshes every
// frame (the daemon's mesh stage) so that nothing is allocated once grown.
struct GridMeshScratch {
  std::vector<int64_t> row_vertices, row_faces;
};
void BuildGridMesh(const DepthField& depth, const GridMeshOptions& options, Mesh* mesh, GridMeshScratch* scratch);

}  // namespace articula::mesh
