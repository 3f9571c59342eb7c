#include "pipeline/io/image_io.h"

#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace articula::io {

Expected<cv::Mat1b> ReadGreyImage(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return Status::Error(path + ": image file not found");
  if (!std::ifstream(path)) return Status::Error(path + ": image file is not readable");
  cv::Mat image;
  try {
    image = cv::imread(path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
    image.release();
  }
  if (image.empty()) return Status::Error(path + ": not a readable image (expected PNG, BMP, TIFF or JPEG)");
  if (image.depth() != CV_8U)
    return Status::Error(path + ": image has " + std::to_string(8 * image.elemSize1()) +
                         "-bit samples, expected 8-bit grey");
  cv::Mat1b grey;
  if (image.channels() == 1)
    grey = image;
  else if (image.channels() == 3)
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else if (image.channels() == 4)
    cv::cvtColor(image, grey, cv::COLOR_BGRA2GRAY);
  else
    return Status::Error(path + ": image has " + std::to_string(image.channels()) + " channels, expected grey");
  return grey;
}

}  // namespace articula::io
