// Pictures written into a directory all or none (`--pictures DIR`): the
// directory made if need be, each PNG to a temporary beside its name, all
// renamed once every one was written.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "pipeline/core/status.h"

namespace articula::cli {

struct Picture {
  std::string name;  // e.g. "visemes.png"
  cv::Mat3b image;
};

// The names written, in order. Errors name the directory and the picture.
Expected<std::vector<std::string>> WritePictures(const std::string& dir, const std::vector<Picture>& pictures);

}  // namespace articula::cli
