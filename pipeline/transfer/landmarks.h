// Landmarks on a target face: the nose tip, the mouth's corners and the
// chin, given in a JSON file (in the mesh's own coordinates and units, as
// stored) or found on the shape and texture:
//   {"nose_tip": [x, y, z], "mouth_corners": [[x, y, z], [x, y, z]], "chin": [x, y, z]}
// Every entry is optional. A given nose tip is where the fit starts and what
// it pins; given corners end the lip line (the mouth is cut from one to the
// other); the chin is checked. Landmarks that contradict the shape (off the
// surface, a "tip" that is not the most prominent point around it, corners
// not either side of the nose and below it, far from the lips' line, a chin
// not below the mouth) are one error naming the landmark. The eyes are left
// to the surface fit.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "pipeline/core/mesh.h"
#include "pipeline/core/status.h"

namespace articula::transfer {

struct FaceLandmarks {
  std::optional<Eigen::Vector3f> nose_tip, chin;
  std::vector<Eigen::Vector3f> mouth_corners;  // none or two
  bool empty() const { return !nose_tip && !chin && mouth_corners.empty(); }
};

Expected<FaceLandmarks> ReadLandmarks(const std::string& path);
std::string LandmarksJson(const FaceLandmarks& landmarks);

struct LandmarkCheckOptions {
  float on_surface_mm = 3;       // a landmark at most this far from the nearest vertex
  float tip_radius_mm = 15;      // the nose tip: the most prominent point (least depth) within this radius ...
  float tip_slack_mm = 2;        // ... give or take this much depth
  float corner_to_line_mm = 8;   // a mouth corner at most this far above or below the lip line's end
};

// `head`: the landmarks and the target in head coordinates (mm, y down,
// z away from the viewer). `name` names the target.
Status CheckLandmarks(const Mesh& target_head, const FaceLandmarks& head, const std::string& name,
                      const LandmarkCheckOptions& options = {});

}  // namespace articula::transfer
