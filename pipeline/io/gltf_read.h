// Binary glTF 2.0 (.glb) read as one triangle mesh: target faces exported
// from Blender, three.js or a scanner's tools, and the files
// io::WriteMorphGlb writes (their morph targets and animations are ignored).
//
// The mesh is every triangle primitive (mode 4) of every mesh the default
// scene reaches (`scene`, else scene 0, else every node that is no node's
// child), each placed by its node's world transform and appended in the
// order the nodes are visited (depth first, children in order). A node whose
// transform mirrors (negative determinant) has its triangles' winding
// reversed, so front faces stay counter-clockwise, as glTF defines.
//
// Coordinates are returned as the file stores them after node transforms,
// in Mesh::vertices_mm despite its name (glTF: metres, y up, +z toward the
// viewer); the caller decides the units and orientation.
//
// Grey is round(255 * mean(r, g, b)) of COLOR_0 (FLOAT, or normalized
// UNSIGNED_BYTE or UNSIGNED_SHORT, VEC3 or VEC4), or empty when any
// primitive read has no COLOR_0.
#pragma once

#include <string>

#include "pipeline/core/mesh.h"
#include "pipeline/core/status.h"

namespace articula::io {

// Errors are one line starting with the path: not a .glb, a version other
// than 2, a truncated file or chunk, JSON that does not parse, no triangles,
// external or data-URI buffers, a required extension (named), sparse
// accessors, accessors of the wrong type or outside the BIN chunk, indices
// out of range, non-finite positions, a node hierarchy that is not a tree.
Expected<Mesh> ReadGlb(const std::string& path);

}  // namespace articula::io
