// Wavefront OBJ meshes, as face-model templates often come: `v x y z`
// (an optional colour after is ignored), `f` with 1-based or negative
// indices in any of the forms `i`, `i/t`, `i//n`, `i/t/n`, polygons split
// into a fan of triangles; everything else (normals, texture coordinates,
// groups, materials) is skipped. Errors name the file and line.
#pragma once

#include <string>

#include "pipeline/core/mesh.h"
#include "pipeline/core/status.h"

namespace articula::io {

Expected<Mesh> ReadObj(const std::string& path);

}  // namespace articula::io
