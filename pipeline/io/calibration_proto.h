// Conversion between Calibration and its protobuf message (proto/articula/
// calibration.proto), the form it takes in sessions and on the wire.
#pragma once

#include "articula/calibration.pb.h"
#include "pipeline/core/calibration.h"
#include "pipeline/core/status.h"

namespace articula::io {

proto::Calibration CalibrationToProto(const Calibration& calibration);
// Checks field lengths and validates the result.
Expected<Calibration> CalibrationFromProto(const proto::Calibration& message);

}  // namespace articula::io
