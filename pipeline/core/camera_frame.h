// A camera frame with the identity every frame carries through the pipeline.
#pragma once

#include <cstdint>

#include <opencv2/core.hpp>

namespace articula {

struct CameraFrame {
  cv::Mat1b image;              // 8-bit grey, camera resolution
  uint64_t sequence = 0;        // sensor frame counter, +1 per exposure
  int64_t sensor_time_ns = 0;   // exposure start on the camera clock
  int64_t host_time_ns = 0;     // arrival on the host monotonic clock
  int pattern_index = 0;        // index of the projected pattern within its group
};

}  // namespace articula
