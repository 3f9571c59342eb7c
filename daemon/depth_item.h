// A depth field with the identity of its 3D frame, as it leaves decode for
// the output stages (mesh, publish, registration).
#pragma once

#include <cstdint>

#include "pipeline/core/depth_field.h"
#include "pipeline/sync/frame_identity.h"

namespace articula::daemon {

struct DepthItem {
  DepthField depth;
  sync::FrameIdentity id;         // index, first camera sequence, its exposure (camera clock)
  int64_t last_host_time_ns = 0;  // when the group's last frame arrived (host monotonic clock)
};

}  // namespace articula::daemon
