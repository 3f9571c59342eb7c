// The reference parameterisation of registration: cylindrical coordinates
// about the head's vertical axis.
// A face seen from the front is one surface per (angle, height), so a depth
// field carried into the reference head frame becomes a two-channel image on
// a fixed grid: the radius from the axis (mm) and the grey texture. Optical
// flow between two such images is the dense correspondence, and the grid's
// cells inside the common crop are the reference mesh's vertices.
//
// The axis is parallel to the reference camera's y axis (the rig films an
// upright head), at the face's lateral centre and axis_depth_mm behind its
// median depth; angle 0 faces the camera and grows toward +x. Where the axis
// sits only changes how evenly the grid samples the face, never what
// corresponds to what: every frame is mapped onto the same grid.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "pipeline/core/depth_field.h"
#include "pipeline/core/status.h"
#include "pipeline/register/rigid_align.h"

namespace articula::reg {

struct CylinderGrid {
  double axis_x_mm = 0, axis_z_mm = 0;       // the axis, in reference camera coordinates
  double angle0_rad = 0, angle_step_rad = 0; // column c is at angle0 + c * step
  double height0_mm = 0, height_step_mm = 0; // row r is at y = height0 + r * step
  int cols = 0, rows = 0;

  // Fractional (column, row) and radius of a point in reference coordinates.
  cv::Point2d CellOf(const Eigen::Vector3d& p, double* radius) const;
  // The point at fractional (column, row) and radius.
  Eigen::Vector3d PointAt(double col, double row, double radius) const;
  cv::Size size() const { return {cols, rows}; }
};

struct CylinderGridOptions {
  double cell_mm = 0.5;         // cell spacing on the face (at its median radius): the camera's ~0.45 mm per pixel
  double axis_depth_mm = 90;    // behind the face's median depth: about the head's half depth
  int margin_cells = 4;         // around the reference's surface
  // Below it too: the jaw opens by up to ~20 mm and carries the chin down,
  // out of the reference's extent; the grid must still hold it.
  double chin_margin_mm = 20;
  bool IsValid(std::string* error) const;
};

// The grid that covers the valid surface of `reference` (in its own camera
// coordinates, which become the reference head frame). Fails on a field
// with too little valid surface to place the axis.
Expected<CylinderGrid> MakeCylinderGrid(const DepthField& reference, const CylinderGridOptions& options);

struct CylinderImage {
  cv::Mat1f radius;  // mm; NaN where not valid
  cv::Mat1f grey;    // grey levels; 0 where not valid
  cv::Mat1b valid;   // 255 where a surface covers the cell
  // Scratch of MapToCylinder, kept so that mapping every frame allocates
  // nothing once sized: each depth pixel's (col, row, radius, grey) and
  // whether it lands on the grid; each 2x2 block's (quad's) whether it is
  // surface; per row of quads and per run of kQuadRun of them, the range of
  // grid rows they reach (lo, hi), so that a band of grid rows visits only
  // the runs that reach it.
  static constexpr int kQuadRun = 16;
  cv::Mat4f projected;
  cv::Mat1b on_grid;
  cv::Mat1b quad;
  cv::Mat2f run_rows;              // (h - 1) x (runs + 1): column `runs` holds the whole row's range
};

struct CylinderMapOptions {
  // Cells of the depth grid spanning more depth than this are a
  // discontinuity, not surface (the mesh's rule, pipeline/mesh/grid_mesh.h).
  double max_depth_jump_mm = 3.0;
  bool IsValid(std::string* error) const;
};

// Resamples `depth` onto the grid after carrying its points into the
// reference head frame (p_ref = reference_from_frame.rotation * p +
// translation): every 2x2 block of valid pixels within max_depth_jump_mm is
// two triangles, rasterised with radius and grey interpolated linearly over
// them; where two surfaces cover a cell the outer one (larger radius) wins.
// Written by hand: OpenCV fills polygons with constants only. Parallel over
// bands of the depth field's rows. *out is reused (no allocation once sized).
void MapToCylinder(const DepthField& depth, const RigidPose& reference_from_frame, const CylinderGrid& grid,
                   const CylinderMapOptions& options, CylinderImage* out);

// Bilinear radius and grey at fractional (col, row); false unless every
// neighbouring cell with weight is valid (four; on a cell's column or row
// two, on the cell itself one: a vertex sampled at its own cell is that
// cell's).
bool SampleCylinder(const CylinderImage& image, double col, double row, double* radius, double* grey);

// a_from_b from b_from_a.
RigidPose Inverse(const RigidPose& b_from_a);

}  // namespace articula::reg
