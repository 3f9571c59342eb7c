// One face surface fitted onto another, in two steps (the source is the
// viseme space's face, the target the neutral mesh, both in head
// coordinates):
// 1. a similarity (rotation, translation, one scale) by trimmed ICP:
//    Umeyama's closed form (Eigen) on each source vertex's nearest target
//    vertex, started from the nose tips;
// 2. a non-rigid fit: a displacement per source vertex minimising
//      sum_i w_i |v_i + d_i - p_i|^2 + alpha sum_(i,j) |d_i - d_j|^2
//    where p_i is v_i's foot on the tangent plane of its nearest target
//    vertex, w_i is 1 for a plausible pair (close, normals agreeing, not on
//    the target's border) and 0 otherwise, and the second sum runs over the
//    source mesh's edges (a membrane). alpha falls over a schedule (stiff
//    first, so the whole face moves before details do; Amberg et al. 2007's
//    stiffness schedule, with a translation per vertex instead of an affine
//    map). Each step is one sparse Cholesky factorisation (Eigen) with three
//    right-hand sides.
// Written here: no packaged library does non-rigid ICP.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "pipeline/core/mesh.h"
#include "pipeline/core/status.h"

namespace articula::transfer {

struct SurfaceFitOptions {
  int rigid_iterations = 40;
  double rigid_trim = 0.8;               // the nearest pairs kept per iteration
  std::vector<double> stiffness = {100, 30, 10, 3, 1};  // alpha per stage, per edge against a data weight of 1
  int iterations_per_stage = 3;
  double max_distance_mm = 6;            // a pair farther than this is not plausible
  double max_normal_angle_deg = 50;
  double landmark_weight = 20;           // a landmark pair's pull, against a plausible pair's 1
  bool IsValid(std::string* error) const;
};

struct Similarity {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  double scale = 1;
  Eigen::Vector3f operator()(const Eigen::Vector3f& p) const;
};

struct SurfaceFit {
  Similarity similarity;                 // source -> target
  std::vector<Eigen::Vector3f> fitted;   // the source vertices on the target (similarity, then displacement)
  double rigid_rms_mm = 0;               // the kept pairs' distance after step 1
  double rms_mm = 0;                     // plausible pairs' distance to the target surface after step 2
  double plausible = 0;                  // the share of source vertices with a plausible pair at the end
};

// A source vertex that must land on a target point (the nose tip; given landmarks).
struct LandmarkPair {
  uint32_t source_vertex = 0;
  Eigen::Vector3f target_point;
};

// `source_tip`, `target_tip`: the nose tips (face_frame.h), where step 1
// starts; they are a landmark pair of step 2 too, with `landmarks`.
Expected<SurfaceFit> FitSurface(const Mesh& source, const Mesh& target, const Eigen::Vector3f& source_tip,
                                const Eigen::Vector3f& target_tip, const SurfaceFitOptions& options = {},
                                std::vector<LandmarkPair> landmarks = {});

// Area-weighted vertex normals (unit; zero for a vertex without faces).
std::vector<Eigen::Vector3f> VertexNormals(const Mesh& mesh);
// Vertices on the mesh's border (an edge used by one face only).
std::vector<bool> BorderVertices(const Mesh& mesh);

}  // namespace articula::transfer
