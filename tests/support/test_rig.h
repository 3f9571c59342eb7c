// The rig description tests write their sessions with: the simulator's
// distorted calibration and the default ps3+2 codec, under a name the test
// can check on the way back.
#pragma once

#include <string>

#include "pipeline/io/session.h"
#include "pipeline/sim/default_rig.h"

namespace articula::testing {

inline io::RigDescription DistortedPs32Rig(const std::string& rig_id) {
  io::RigDescription rig;
  rig.rig_id = rig_id;
  rig.calibration = sim::DistortedRigCalibration();
  rig.codec.name = "ps3+2";
  rig.codec.projector_size = rig.calibration.projector_size;
  return rig;
}

}  // namespace articula::testing
