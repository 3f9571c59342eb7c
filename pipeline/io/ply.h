// Triangle meshes as binary little-endian PLY:
//   element vertex: float x y z (mm, camera coordinates), uchar red green blue
//                   (the grey value in all three, so every viewer shows it)
//   element face:   list uchar int vertex_indices
#pragma once

#include <string>

#include "pipeline/core/mesh.h"
#include "pipeline/core/status.h"

namespace articula::io {

std::string EncodePly(const Mesh& mesh);
Status WritePly(const Mesh& mesh, const std::string& path);
// Reads binary little-endian PLY with float x y z, optional uchar red/green/blue
// (grey taken from red) and triangle faces (list uchar|int int|uint).
Expected<Mesh> ReadPly(const std::string& path);

}  // namespace articula::io
