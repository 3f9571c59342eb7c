// Registration of depth fields to one reference face: every vertex of the
// reference mesh followed through every frame. Per frame, in order:
//   1. markers followed (markers.h; see Registrar for which templates);
//   2. the head pose from the rigid markers (rigid_align.h, marker_roles.h);
//   3. the mouth interior removed inside the rectangle the mouth markers
//      span (preprocess/mouth_interior.h), what is not connected to the
//      face removed, holes filled (preprocess/hole_fill.h);
//   4. the field carried into the reference head frame and mapped onto the
//      reference's cylinder grid (cylinder_map.h);
//   5. optical flow from the reference's two-channel image to the frame's
//      (optical_flow.h), started from the markers' moves spread over the
//      grid (an affine fit of the jaw's markers below the mouth), the
//      reference's radius channel moved by the radius change the markers
//      saw (the jaw swings back as it drops: not motion);
//   6. the shape and texture vectors: each reference vertex at its cell
//      plus flow, on the frame's surface, in the reference head frame.
// The reference is a frame of some session, preprocessed the same way; its
// head frame is its camera frame. Every step treats a frame as it treated
// the reference, so that the reference frame itself registers exactly: the
// identity pose, every marker found where it is, zero flow, every vertex
// at its own place (tests/register/reference_self_test.cc). The reference
// mesh's vertices are its valid cells, every vertex_step cells; the common
// crop (the cells valid in the reference and every rigidly aligned frame)
// is known only once all frames are in, and is written last
// (docs/FORMATS.md).
#pragma once

#include <initializer_list>
#include <optional>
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
  // The rigid markers, with the reference frame's templates (and every
  // marker until it has a template of its own).
  MarkerTrackOptions track;
  // The markers speech moves (lips, jaw, cheeks), each with the template
  // cut where it was last found, searched for over +-10 pixels (the jaw
  // drops up to 11 pixels between 3D frames, and turns around, beyond
  // what the speed it had predicts), a fifth of the window allowed off
  // the surface (the chin's shadow edge as it drops)...
  MarkerTrackOptions follow = [] {
    MarkerTrackOptions o;
    o.search_px = 30;
    o.max_invalid_fraction = 0.2;
    return o;
  }();
  // ...then looked for with the reference's template within +-3 pixels of
  // that, and kept only if found there: a chain of templates drifts, and
  // can walk off its marker onto plain skin beside it and follow that. The
  // stretched lips' markers no longer look like the reference's (50 grey
  // levels RMS allowed), but plain skin costs about the template's own
  // variance, the marker under it a fraction (max_sqdiff_to_variance).
  // As set, the 95th percentile error with the mouth open is 1.32-1.49 mm on
  // six virtual-rig sessions (docs/PERFORMANCE.md, "Tuning history").
  MarkerTrackOptions confirm = [] {
    MarkerTrackOptions o;
    o.search_px = 16;
    o.max_mean_sqdiff = 2500;
    o.max_sqdiff_to_variance = 0.75;
    o.max_invalid_fraction = 0.2;
    return o;
  }();
  // A non-rigid marker lost in a frame but followed into the one before
  // (the jaw's, as it drops fastest) still guides the first guess there: its
  // last move carried on at its last speed, at this weight (a found marker
  // weighs 1; docs/PERFORMANCE.md, "Tuning history").
  double lost_marker_weight = 0.5;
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
  // noisy solve that smoothing beats.
  // The first guess from the markers (MarkerFlow in registration.cc) is
  // within a few cells, so the flow refines it from two levels (one
  // halving): the coarser levels blur the open mouth's edges into the
  // lips and chin and pull them.
  // Relaxed cells hold on to what the coarser level and the markers gave
  // them by one confident neighbour's worth (relax_anchor).
  // Each value measured against others: docs/PERFORMANCE.md, "Tuning history".
  FlowOptions flow = [] {
    FlowOptions o;
    o.min_eigen = 64;
    o.warm_levels = 2;
    o.relax_anchor = 1;
    return o;
  }();
  // The mouth rectangle: the mouth markers' bounding box grown by this on
  // every side (pixels; ~4 mm: the lips reach past the markers on them).
  int mouth_margin_px = 10;
  // The flow's first channel is the radius times this (grey levels per
  // mm). The grey texture carries the skin's fine detail, the radius the
  // shape where there is none (the lips); weighed more, the radius's
  // measurement noise and the slopes' resampling pull the flow
  // (docs/PERFORMANCE.md, "Tuning history").
  double radius_weight = 3;
  // The grey channel is divided by its local mean over this Gaussian
  // (cells; 4 mm): the projector's shading of the face changes slowly over
  // it as the head moves, the skin's 3 mm texture does not average out
  // (docs/PERFORMANCE.md, "Tuning history").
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

// The defaults for a grid of cell_mm cells (the defaults are for 0.5 mm):
// the lengths kept in mm (the vertices 1 mm apart, the shading's Gaussian
// 4 mm) and the flow's contrast floor scaled with the cell's area (a
// gradient per cell grows with the cell). A 1 mm grid halves the cost of
// the map and the flow (articulad's live default, docs/SERVICE.md) at about
// the same accuracy on the test sessions (docs/PERFORMANCE.md, "Registration").
RegistrationOptions RegistrationOptionsForCell(double cell_mm);

struct ReferenceFace {
  DepthField depth;                      // the reference frame, preprocessed
  // Its texture as captured (preprocessing fills texture too): the markers'
  // templates, searched for in the frames' textures as captured; compared
  // where marker_mask is set: valid as captured, outside the mouth's
  // interior (teeth and cavity, whose look changes as the mouth opens).
  cv::Mat1b marker_texture, marker_mask;
  cv::Matx33d camera_matrix;             // its pinhole grid
  // Detected, on its surface, and found by the tracker at their own place
  // (Registrar's templates and options.track), with 3D points fitted on
  // the frame as captured (the head pose's) and on `depth` (the markers'
  // moves', measured on each frame's preprocessed field).
  std::vector<Marker2D> markers;
  std::vector<Eigen::Vector3d> marker_points, marker_points_preprocessed;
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
// are too few to anchor a pose or ring the mouth. Markers the tracker
// would lose in this very frame (a shadow's edge across the template's
// window) are left out: they would be lost in every frame like it.
Expected<ReferenceFace> MakeReference(const DepthField& depth, const cv::Matx33d& camera_matrix,
                                      const RegistrationOptions& options);

struct StepTimes {
  double track_ms = 0, rigid_ms = 0, preprocess_ms = 0, map_ms = 0, flow_ms = 0, sample_ms = 0;
  double total() const { return track_ms + rigid_ms + preprocess_ms + map_ms + flow_ms + sample_ms; }
};

// A marker's move from the reference to a frame, on the reference grid.
struct MarkerMove {
  cv::Point2d cell;       // the marker's reference cell
  Eigen::Vector3d move;   // cells (col, row) and radius change (mm)
  double weight = 1;      // 1 measured; less when predicted from earlier frames
};

struct FrameRegistration {
  RigidPose frame_from_reference;         // frame camera = R * reference head + t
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
  // rigid ones; for those speech moves, the one cut where each was last
  // found, confirmed with the reference's: options.follow and confirm),
  // each searched for where it would be at the speed it had (lips move up to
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
  // Non-rigid marker i searched for with its last template around each
  // centre in turn, the first found pulled to the reference's template.
  TrackedMarker FindNonRigid(size_t i, std::initializer_list<cv::Point2d> centres, const DepthField& depth) const;
  const ReferenceFace& reference_;
  RegistrationOptions options_;
  std::vector<TrackedMarker> markers_;
  std::vector<cv::Point2d> before_;     // each marker two frames back (NaN: not found)
  // Non-rigid markers: each one's template where it was last found, the
  // marker's pixel in it, and that pixel in its frame.
  std::vector<cv::Mat1b> patches_;
  std::vector<cv::Point2d> patch_anchor_, last_seen_;
  std::vector<cv::Point2d> predicted_;
  bool have_pose_ = false;
  RigidPose last_frame_from_reference_;
  // Each marker's move in the last frame and the one before (none: not measured).
  std::vector<std::optional<MarkerMove>> last_moves_, before_moves_;
  cv::Mat2f reference_image_;           // the reference's flow image with the markers' radius change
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
