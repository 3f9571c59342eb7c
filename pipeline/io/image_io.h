// Reading camera images from files (PNG, BMP, TIFF, ... via OpenCV).
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "pipeline/core/status.h"

namespace articula::io {

// An 8-bit grey image. Colour images are converted to grey (BT.601 weights);
// 16-bit or floating-point images are refused rather than silently rescaled.
Expected<cv::Mat1b> ReadGreyImage(const std::string& path);

}  // namespace articula::io
