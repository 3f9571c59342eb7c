// Calibration files in OpenCV FileStorage format (XML or YAML, by extension),
// with SLStudio's field names so its calibration.xml reads as it is:
//   Kc, kc        camera matrix (3x3) and distortion (k1 k2 p1 p2 k3 [...])
//   Kp, kp        projector matrix and distortion
//   Rp, Tp        proj_from_cam rotation (3x3) and translation (3x1, mm)
//   frameWidth, frameHeight   camera image size
//   screenResX, screenResY    projector resolution
// Reading validates (Calibration::Validate) and names the file and the field
// in every error.
#pragma once

#include <string>

#include "pipeline/core/calibration.h"
#include "pipeline/core/status.h"

namespace articula::io {

Expected<Calibration> ReadCalibration(const std::string& path);
// The same from text in memory (a session's attachment); `name` names the
// source in errors.
Expected<Calibration> ParseCalibration(const std::string& text, const std::string& name);
// .xml, .yml or .yaml; written atomically, matrices in double precision.
Status WriteCalibration(const Calibration& calibration, const std::string& path);
Expected<std::string> EncodeCalibration(const Calibration& calibration, bool yaml);

}  // namespace articula::io
