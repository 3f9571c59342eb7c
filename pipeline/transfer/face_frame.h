// How a target face mesh is stored: its units (metres, as face-model
// templates are, or millimetres), which way is up (+y or -y) and which way
// it faces (+z or -z), found from the mesh or given; and the turn and scale
// that bring it into head coordinates (mm; x right, y down, z away from the
// viewer), the frame the viseme space works in.
//
// Found from the shape, for a face mesh whose axes are those of a face:
// - units: the size across (a face is ~0.2 m or ~200 mm);
// - facing: the nose tip is the most prominent extreme along the depth
//   axis (it stands 15-20 mm out of the face around it; a rim or the back
//   of a head does not);
// - up: along the face's midline the nose falls away steeply below its tip
//   (to the upper lip) and slowly above it (to the bridge).
#pragma once

#include <string>

#include <Eigen/Core>

#include "pipeline/core/mesh.h"
#include "pipeline/core/status.h"

namespace articula::transfer {

struct FaceFrameOptions {
  std::string units = "auto";   // mm, m or auto
  std::string up = "auto";      // +y, -y or auto
  std::string facing = "auto";  // +z, -z or auto
  bool IsValid(std::string* error) const;
};

struct FaceFrame {
  double to_mm = 1;
  Eigen::Matrix3f rotation = Eigen::Matrix3f::Identity();  // head = rotation * (to_mm * target)
  std::string units, up, facing;                            // as found or given
  Eigen::Vector3f nose_tip_head = Eigen::Vector3f::Zero();  // head coordinates (mm)
  double nose_prominence_mm = 0;                            // how far the tip stands out of its surroundings
  double profile_asymmetry_mm = 0;                          // how much deeper below the tip than above it
  Eigen::Vector3f ToHead(const Eigen::Vector3f& target) const;
  Eigen::Vector3f ToTarget(const Eigen::Vector3f& head) const;
};

// `name` names the mesh in errors, which say what to pass when the shape
// cannot tell.
Expected<FaceFrame> FindFaceFrame(const Mesh& target, const std::string& name, const FaceFrameOptions& options = {});

}  // namespace articula::transfer
