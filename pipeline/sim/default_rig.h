// The virtual rig's calibration: a 640x480 camera (f = 1200 px, 27 x 20 deg
// field, 267 x 200 mm at 500 mm: a face fills most of the frame) and a
// 1280x800 projector (f = 2000 px) 150 mm to the camera's right, turned
// 16.7 degrees so the two optical axes meet 500 mm in front of the camera.
// The 150 mm baseline at 500 mm gives about 0.8 mm of depth per projector
// column, which phase shifting resolves to a small fraction of a column.
#pragma once

#include "pipeline/core/calibration.h"

namespace articula::sim {

Calibration DefaultRigCalibration();
// Same rig with a camera lens that has radial distortion (k1 = -0.12,
// k2 = 0.05: about 5 px at the image corners).
Calibration DistortedRigCalibration();

}  // namespace articula::sim
