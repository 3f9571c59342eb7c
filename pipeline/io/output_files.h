// Writes a reconstruction to the files a user asked for, chosen by extension:
// .pcd organized point cloud, .ply mesh, .png surface picture. All files are
// written to temporaries first and renamed only when every one succeeded, so
// a failure leaves no partial output.
#pragma once

#include <string>
#include <vector>

#include "pipeline/core/depth_field.h"
#include "pipeline/core/status.h"
#include "pipeline/mesh/grid_mesh.h"

namespace articula::io {

// Checks extensions and that the directories exist, before any work is done.
Status CheckOutputPaths(const std::vector<std::string>& paths);
Status WriteOutputs(const DepthField& depth, const mesh::GridMeshOptions& mesh_options,
                    const std::vector<std::string>& paths);

}  // namespace articula::io
