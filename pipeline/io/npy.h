// NumPy .npy arrays (format version 1.0): a 10-byte preamble, a Python dict
// header (dtype, order, shape) padded to a multiple of 64 bytes, then the raw
// little-endian data in C order. Every Python user reads them with
// numpy.load; ground truth that is not a point cloud (surface coordinates,
// per-pixel labels) is written this way. Hand-written: no Debian package
// writes .npy from C++, and the format is a few lines.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "pipeline/core/status.h"

namespace articula::io {

// CV_8U, CV_16U, CV_32F or CV_64F with any channel count: shape (rows, cols)
// for one channel, (rows, cols, channels) otherwise.
Expected<std::string> EncodeNpy(const cv::Mat& array);
Status WriteNpy(const cv::Mat& array, const std::string& path);
// Reads what WriteNpy writes (C order, little-endian, those element types,
// 2 or 3 dimensions).
Expected<cv::Mat> ReadNpy(const std::string& path);

}  // namespace articula::io
