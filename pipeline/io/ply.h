// Triangle meshes as PLY. Written as binary little-endian:
//   element vertex: float x y z (mm, camera coordinates), uchar red green blue
//                   (the grey value in all three, so every viewer shows it)
//   element face:   list uchar int vertex_indices
// Read in all three PLY formats (ascii, binary_little_endian,
// binary_big_endian), as scanners and mesh tools write them.
#pragma once

#include <string>

#include "pipeline/core/mesh.h"
#include "pipeline/core/status.h"

namespace articula::io {

std::string EncodePly(const Mesh& mesh);
Status WritePly(const Mesh& mesh, const std::string& path);

// Reads a PLY mesh in any of the three formats:
//   vertex: x y z of any scalar type; optional red/green/blue (uchar 0-255 or
//           float 0-1) -> grey = round(mean of the three), else grey empty;
//           other properties (normals, texture coordinates, ...) skipped
//   face:   list vertex_indices (or vertex_index) of any integer types;
//           polygons become fans of triangles; other face properties skipped
//   other elements (edges, materials, ...) skipped.
// A file without a face element gives a mesh without faces. Errors name the
// file and the line (ascii) or the element and row (binary) and what was
// expected; header counts are checked against the file's size before
// anything is allocated from them.
Expected<Mesh> ReadPly(const std::string& path);

}  // namespace articula::io
