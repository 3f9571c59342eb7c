// The true position of a set of vertices (a registration reference's mesh)
// at any instant of a simulated utterance: each vertex is given the
// material point it names on the neutral face (through the reference
// frame's truth: surface_xy at the pixel it projects to, refined on the head
// model), and that point is carried through the head model's articulation
// to any pose. Positions are in the reference head frame, the reference
// frame's camera coordinates (reg::ReferenceFace, docs/FORMATS.md), so they
// compare directly with a registered frame's shape.
//
// Which material point a vertex names. A measured vertex is off the true
// surface by its measurement error; its material point is where a line
// through it meets the true surface of the reference instant. The line is
// the camera ray through the vertex unless a direction is given per vertex:
// a registration reference's vertex is its cylinder-grid cell at a measured
// radius (reg::CylinderGrid), so its line is the cell's radial ray (the
// grid's horizontal ray from the axis through the vertex), the same
// definition tests/register/registration_test.cc scores registration by.
// The rendered truth's surface_xy is only good to ~0.35 mm (each pixel takes
// the material coordinates of the nearest 0.5 mm height-map sample), so it
// only starts the search; Newton steps on HeadModel::SkinToHead at the
// reference pose then put the material point on the line to 1e-4 mm.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "pipeline/core/status.h"
#include "pipeline/sim/head_model.h"
#include "pipeline/sim/head_script.h"

namespace articula::sim {

struct GroupTruth;

struct VertexTruthOptions {
  // A vertex farther than this from the true surface along its line (its
  // measurement error; reconstruction is good to ~0.1 mm) names no
  // material point: it is not on the face (a filled hole, the wall).
  double max_offset_mm = 1.0;
  // The head model at the reference pose must agree with the rendered
  // truth (points_mm) at the vertices' pixels: the median difference along
  // the camera rays is 0.002-0.003 mm when pose and truth are the same instant
  // (the truth is a 0.5 mm height map of the model); a pose from another
  // frame, or another session's truth, is refused.
  double max_median_truth_mm = 0.05;
  bool IsValid(std::string* error) const;
};

// The reference frame's ground truth, as RigSimulator::RenderTruth gives it
// and `articula simulate --ground-truth` writes it (docs/FORMATS.md).
struct ReferenceFrameTruth {
  cv::Mat surface_xy;          // CV_32FC2, H x W: material coordinates (mm), NaN off skin and lips (_surface.npy)
  cv::Mat points_mm;           // CV_32FC3, H x W: the true surface, camera frame, mm (.pcd)
  cv::Matx33d camera_matrix;   // the pinhole grid of both (Kc)
  ScenePose pose;              // the instant's articulation, blink and cam_from_head (frames.csv)
  static ReferenceFrameTruth FromGroup(const GroupTruth& truth, const cv::Matx33d& camera_matrix);
};

// What Create found, vertex by vertex (each vertex is counted once, at the
// first test it fails).
struct VertexTruthSummary {
  size_t vertices = 0;
  size_t known = 0;          // with material coordinates
  size_t off_image = 0;      // not finite, behind the camera, or projecting outside the truth
  size_t off_skin = 0;       // no skin or lip pixel within a pixel of its projection (wall, eyes, mouth interior)
  size_t unsettled = 0;      // no material point on its line near the truth's guess, or one not seen on the skin
  size_t too_far = 0;        // farther than max_offset_mm from the surface along its line
  size_t hidden = 0;         // its material point is hidden from the camera (the truth sees a nearer surface)
  double median_offset_mm = 0;      // |vertex - material point| along the lines, over known vertices
  double median_truth_mm = 0;       // the model against the rendered truth (see max_median_truth_mm)
  std::string Describe() const;
};

class VertexTruth {
 public:
  // vertices: #V points, reference camera frame (mm). directions: empty
  // (camera rays), or #V unit vectors, the line through each vertex along
  // which its material point is sought. Fails, naming the field, on arrays
  // of the wrong type or size, or when the pose does not match the truth.
  static Expected<VertexTruth> Create(const HeadModel& head, const ReferenceFrameTruth& reference,
                                      const std::vector<cv::Vec3f>& vertices,
                                      const std::vector<cv::Vec3f>& directions = {},
                                      const VertexTruthOptions& options = {});
  // Vertices whose material points are known already (a mesh made from the
  // head model, sim/neutral_mesh.h), in the head model's own coordinates.
  static VertexTruth FromMaterial(std::vector<cv::Vec2d> material);

  // Per vertex: material coordinates (mm on the neutral face), NaN where
  // unknown; the signed distance from its material point at the reference
  // pose to the vertex along its line (mm; NaN where unknown).
  const std::vector<cv::Vec2d>& material() const { return material_; }
  const std::vector<float>& offset_mm() const { return offset_mm_; }
  size_t known() const { return summary_.known; }
  const VertexTruthSummary& summary() const { return summary_; }

  // Where the vertices' material points are at head pose `pose`, in the
  // reference head frame: the reference's cam_from_head applied to
  // HeadModel::SkinToHead(material, pose). NaN for unknown vertices. At the
  // reference pose it reproduces each vertex less its offset.
  void At(const HeadModel& head, const HeadPose& pose, std::vector<cv::Vec3f>* out) const;
  // The same in the camera frame of an instant with that cam_from_head.
  void AtCamera(const HeadModel& head, const ScenePose& pose, std::vector<cv::Vec3f>* out) const;

 private:
  VertexTruth() = default;
  std::vector<cv::Vec2d> material_;
  std::vector<float> offset_mm_;
  cv::Matx33d ref_rotation_ = cv::Matx33d::eye();
  cv::Vec3d ref_translation_mm_;
  VertexTruthSummary summary_;
};

}  // namespace articula::sim
