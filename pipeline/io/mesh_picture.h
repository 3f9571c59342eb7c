// Pictures of triangle meshes for figures (the offline trainer's --pictures):
// a shaded orthographic rendering, a colour ramp for per-vertex scalars
// (weight maps, displacements), and a captioned gallery of tiles.
//   vertices  #V points, camera-like coordinates in mm: x right, y down, z away from the viewer
//   faces     #F*3 vertex indices, three per triangle (either winding: the shading is two-sided)
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace articula::io {

// The background of a mesh picture and of a gallery's caption bands (BGR, dark blue-grey).
inline const cv::Vec3b kMeshBackground{40, 30, 25};
// Height of the caption band under each gallery tile, px.
inline constexpr int kGalleryCaptionPx = 28;

struct MeshView {
  int width = 480, height = 560;  // output size, px
  // Orthographic view along +z. The box (x, y extent in mm) is scaled uniformly to fit the image less
  // `margin` of its width on the left and right and of its height at the top and bottom, and centred:
  // meshes rendered with the same box line up pixel for pixel. Empty: the box of the mesh's finite vertices.
  cv::Rect2d box_mm;
  double margin = 0.05;                // fraction of the image left on each side of the box
  cv::Vec3d light = {-0.4, -0.5, -1};  // direction toward the light (upper left, toward the viewer)

  bool IsValid(std::string* error) const;
};

// Lambert shading with a little ambient from area-weighted per-vertex normals, interpolated per pixel;
// z-buffered (nearest wins); triangles with a non-finite vertex are left out (holes). `colour`: per-vertex
// BGR tint, empty for a warm skin tone. Throws std::invalid_argument, naming the field, for an invalid
// view, a face count not a multiple of 3, a face index out of range or a colour count other than #V.
// The x, y extent of the finite vertices (mm); empty when there are none.
cv::Rect2d MeshBox(const std::vector<cv::Vec3f>& vertices);

cv::Mat3b RenderMesh(const std::vector<cv::Vec3f>& vertices, const std::vector<uint32_t>& faces,
                     const MeshView& view, const std::vector<cv::Vec3b>& colour = {});

// Per-vertex colours for scalar values (e.g. a weight map 0..1): blue at `lo`, through cyan and yellow,
// red at `hi`; values clamped to [lo, hi], NaN mid grey. hi <= lo maps every finite value to blue.
std::vector<cv::Vec3b> ColourRamp(const std::vector<float>& values, float lo, float hi);

// Tiles in rows of `columns` (fewer when there are fewer tiles), each in a cell the size of the largest
// tile (centred at its top) with its caption in a band of kGalleryCaptionPx under it: the image is
// min(columns, #tiles) cells wide and ceil(#tiles / columns) cells plus bands high; empty for no tiles.
// `captions`: one per tile, or empty for none. Throws std::invalid_argument for columns < 1 or a caption
// count other than #tiles.
cv::Mat3b Gallery(const std::vector<cv::Mat3b>& tiles, const std::vector<std::string>& captions, int columns);

}  // namespace articula::io
