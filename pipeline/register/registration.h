// Registration of depth fields to one reference face (issue 5, DESIGN.md
// roadmap step 3): every vertex of the reference mesh followed through
// every frame. Per frame, in order:
//   1. markers followed (markers.h; see Registrar for which templates);
//   2. the head pose from the rigid markers (rigid_align.h, marker_roles.h);
//   3. the mouth interior removed inside the rectangle the mouth markers
//      span (preprocess/mouth_interior.h), holes filled (preprocess/hole_fill.h);
//   4. the field carried into the reference head frame and mapped onto the
//      reference's cylinder grid (cylinder_map.h);
//   5. optical flow from the reference's two-channel image to the frame's
//      (optical_flow.h), started from the markers' moves spread over the
//      grid (an affine fit of the jaw's markers below the mouth);
//   6. the shape and texture vectors: each reference vertex at its cell
//      plus flow, on the frame's surface, in the reference head frame.
// The reference is a frame of some session, preprocessed the same way; its
// head frame is its camera frame. The reference mesh's vertices are its
// valid cells, every vertex_step cells; the common crop (the cells valid in
// the reference and every rigidly aligned frame) is known only once all
// frames are in, and is written last (docs/FORMATS.md).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "pipeline/core/depth_field.h"
#include "pipeline/core/mesh.h"
#include "pipeline/core/status.h"
#include "pipeline/preprocess/hole_fill.h"
#include "pipeline/preprocess/mouth_interior.h"
#include "pipeline/register/cylinder_map.h"
#include "pipeline/register/marker_match.h"
#include "pipeline/register/marker_roles.h"
#include "pipeline/register/markers.h"
#include "pipeline/register/optical_flow.h"
#include "pipeline/register/rigid_align.h"

namespace articula::reg {

struct RegistrationOptions {
  MarkerDetectOptions detect;
  MarkerTrackOptions track;
  MarkerRoleOptions roles;
  // Markers' 3D points are good to ~0.1-0.2 mm (markers.h): one 0.6 mm
  // off moves with something other than the head (an eye's white under a
  // closing lid, a brow).
  RigidAlignOptions rigid = [] {
    RigidAlignOptions o;
    o.outlier_mm = 0.6;
    return o;
  }();
  MarkerMatchOptions match;
  preprocess::MouthInteriorOptions mouth;
  preprocess::HoleFillOptions fill;
  CylinderGridOptions grid;
  CylinderMapOptions map;
  // The flow trusts its full-resolution windowed solve only at strong
  // features (markers, eye and lip edges: min_eigen 64, (grey levels per
  // cell)^2; coarser levels a quarter per halving) and relaxes the rest
  // from them and from the coarser levels: the skin's fine texture gives a
  // noisy solve that smoothing beats. Measured on the virtual rig (95th
  // percentile of the correspondence error over the sentence): 1.82 mm at
  // min_eigen 1, 1.44 at 4 (the flow's own default), 1.31 at 8, 1.25 at 16,
  // 1.15 at 64, 1.15 at 128 (measured before the jaw's first guess). The
  // relaxed cells hold on to what the coarser levels and the markers gave
  // them (relax_anchor 4, four confident neighbours' worth): with the mouth
  // open wide the 95th percentile went from 2.86 mm (0) to 2.71 (1), 2.53
  // (4), 2.45 (16), while over the whole sentence it moved from 1.05 to
  // 1.07 (4) and 1.10 mm (16).
  FlowOptions flow = [] {
    FlowOptions o;
    o.min_eigen = 64;
    o.relax_anchor = 4;
    return o;
  }();
  // The mouth rectangle: the mouth markers' bounding box grown by this on
  // every side (pixels; ~4 mm: the lips reach past the markers on them).
  int mouth_margin_px = 10;
  // The flow's first channel is the radius times this (grey levels per
  // mm). The grey texture carries the skin's fine detail, the radius the
  // shape where there is none (the lips); weighed more, the radius's
  // measurement noise and the slopes' resampling pull the flow. Measured on
  // the virtual rig's sentence (95th percentile of the correspondence
  // error): 1.33 mm at 2, 1.44 at 3, 1.61 at 5, 3.06 at 20; with the mouth
  // wide open 4.35, 4.16, 4.08, 4.97.
  double radius_weight = 3;
  // The grey channel is divided by its local mean over this Gaussian
  // (cells; 4 mm): the projector's shading of the face changes slowly over
  // it as the head moves, the skin's 3 mm texture does not average out.
  // Measured on the virtual rig: the median error of a second session with
  // the head placed 12-15 mm elsewhere falls from 0.81 to 0.28 mm.
  double shading_sigma_cells = 8;
  int vertex_step = 2;  // reference mesh: a vertex every this many cells
  // The flow starts from the markers' moves spread over this distance
  // (mm): about the spacing of the markers around the mouth.
  double marker_flow_sigma_mm = 8;
  // Fewer rigid markers than this still followed: find them afresh by
  // matching the reference's constellation (a pose from fewer is weak).
  int min_rigid_followed = 8;
  bool IsValid(std::string* error) const;
};

struct ReferenceFace {
  DepthField depth;                      // the reference frame, preprocessed
  cv::Matx33d camera_matrix;             // its pinhole grid
  std::vector<Marker2D> markers;         // detected, with 3D points:
  std::vector<Eigen::Vector3d> marker_points;
  MarkerRoles roles;
  CylinderGrid grid;
  CylinderImage image;
  cv::Mat2f flow_image;                  // FlowImage of image
  cv::Mat1b crop;                        // cells the mesh covers: the reference's valid ones
  std::vector<cv::Point> vertex_cells;   // the mesh's vertices, row-major
  Mesh mesh;                             // vertices (reference head frame), grey, faces
  // Rebuilds vertex_cells and mesh from crop.
  void BuildMesh(int vertex_step);
};

// The reference from one frame. Fails, naming the counts, when its markers
// are too few to anchor a pose or ring the mouth.
Expected<ReferenceFace> MakeReference(const DepthField& depth, const cv::Matx33d& camera_matrix,
                                      const RegistrationOptions& options);

struct StepTimes {
  double track_ms = 0, rigid_ms = 0, preprocess_ms = 0, map_ms = 0, flow_ms = 0, sample_ms = 0;
  double total() const { return track_ms + rigid_ms + preprocess_ms + map_ms + flow_ms + sample_ms; }
};

struct FrameRegistration {
  RigidPose pose;                         // frame camera = R * reference head + t
  RigidAlignResult rigid;
  std::vector<TrackedMarker> markers;     // in reference marker order
  cv::Rect mouth_rect;
  preprocess::MouthInteriorResult mouth;
  preprocess::HoleFillResult fill;
  DepthField depth;                       // the frame, preprocessed
  CylinderImage image;                    // the frame on the reference grid
  cv::Mat2f flow_image;
  cv::Mat2f initial_flow;                 // the markers' guess the flow started from
  FlowResult flow;                        // reference cell -> frame cell
  std::vector<float> shape;               // x1 y1 z1 ... in the reference head frame, mm
  std::vector<float> texture;             // grey per vertex
  std::vector<uint8_t> vertex_valid;      // 1 where the vertex found surface
  int valid_vertices = 0;
  StepTimes times;
};

// Registers the frames of one session in order.
class Registrar {
 public:
  // `start`: where the reference markers are in the session's first frame
  // (AcquireMarkers; ReferenceMarkers when that frame is the reference).
  // Markers are followed with templates (the reference frame's for the
  // rigid ones, the previous frame's for those speech moves), each
  // searched for where it would be at the speed it had (lips move up to
  // ~3 mm, 7 pixels, between 3D frames: more than the search window
  // reaches from a standing start); a marker lost is searched for where
  // the previous frame's flow carried its reference cell (or, without
  // one, where the previous pose puts it), so it is found again.
  Registrar(const ReferenceFace& reference, const RegistrationOptions& options, std::vector<TrackedMarker> start);
  // The depth field is copied (preprocessing changes the copy). Fails when
  // the pose cannot be found (too few rigid markers followed).
  Status Register(const DepthField& depth, FrameRegistration* out);
  // Markers found afresh (AcquireMarkers) in the frame about to be
  // registered; the flow's warm start is kept.
  void Restart(std::vector<TrackedMarker> markers);
  // Rigid markers followed into the last frame (or given at the start).
  int rigid_markers_followed() const;

 private:
  const ReferenceFace& reference_;
  RegistrationOptions options_;
  std::vector<TrackedMarker> markers_;
  std::vector<cv::Point2d> before_;     // each marker two frames back (NaN: not found)
  cv::Mat1b previous_texture_;
  std::vector<cv::Point2d> predicted_;
  bool have_pose_ = false;
  RigidPose last_pose_;
  cv::Mat2f last_flow_;                 // the previous frame's flow and grid image
  CylinderImage last_image_;
};

// The reference's markers where they are in the reference frame itself.
std::vector<TrackedMarker> ReferenceMarkers(const ReferenceFace& reference);

// The reference's markers located in a frame without tracking: detected
// there and matched to the reference's constellation (marker_match.h);
// those not matched are lost. Fails when the constellation is not found
// (no markers in view, another face).
Expected<std::vector<TrackedMarker>> AcquireMarkers(const ReferenceFace& reference, const DepthField& depth,
                                                    const RegistrationOptions& options);

// The two-channel image the flow compares: (radius * weight, grey over its
// local mean * 128; shading_sigma 0: the grey as it is), zero where not
// valid.
void FlowImage(const CylinderImage& image, double radius_weight, double shading_sigma, cv::Mat2f* out);

}  // namespace articula::reg
