// The virtual rig's calibration: a 640x480 camera (f = 1200 px, 27 x 20 deg
// field, 267 x 200 mm at 500 mm: a face fills most of the frame) and a
// 1280x800 projector (f = 2400 px: 267 x 167 mm at 500 mm, the camera's
// width) 250 mm to the camera's right, turned 26.6 degrees so the two optical
// axes meet 500 mm in front of the camera. Depth per projector column is
// z^2 / (f_p b) = 0.42 mm at 500 mm, which phase shifting resolves to a small
// fraction of a column. The baseline trades depth noise (less when wider)
// against nose shadows (longer when wider); docs/PERFORMANCE.md, "Tuning
// history".
#pragma once

#include "pipeline/core/calibration.h"

namespace articula::sim {

Calibration DefaultRigCalibration();
// Same rig with a camera lens that has radial distortion (k1 = -0.12,
// k2 = 0.05: about 5 px at the image corners).
Calibration DistortedRigCalibration();

}  // namespace articula::sim
