#include "pipeline/io/npy.h"

#include <bit>

#include "pipeline/io/atomic_file.h"

namespace articula::io {

static_assert(std::endian::native == std::endian::little, "npy data is written as little-endian");

Expected<std::string> EncodeNpy(const cv::Mat& array) {
  const char* descr = nullptr;
  switch (array.depth()) {
    case CV_8U: descr = "|u1"; break;
    case CV_16U: descr = "<u2"; break;
    case CV_32F: descr = "<f4"; break;
    case CV_64F: descr = "<f8"; break;
    default: return Status::Error("npy: unsupported element type (expected 8/16-bit unsigned or float)");
  }
  std::string shape = "(";
  shape += std::to_string(array.rows);
  shape += ", ";
  shape += std::to_string(array.cols);
  if (array.channels() > 1) shape += ", " + std::to_string(array.channels());
  shape += ")";
  std::string header = std::string("{'descr': '") + descr + "', 'fortran_order': False, 'shape': " + shape + ", }";
  // Preamble (magic 6, version 2, length 2) + header + '\n' padded to 64.
  const size_t total = 10 + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header += '\n';
  std::string out = "\x93NUMPY";
  out += '\x01';
  out += '\x00';
  out += static_cast<char>(header.size() & 0xff);
  out += static_cast<char>(header.size() >> 8);
  out += header;
  const cv::Mat c = array.isContinuous() ? array : array.clone();
  out.append(reinterpret_cast<const char*>(c.data), c.total() * c.elemSize());
  return out;
}

Status WriteNpy(const cv::Mat& array, const std::string& path) {
  auto bytes = EncodeNpy(array);
  if (!bytes) return Status::Error(path + ": " + bytes.message());
  return WriteFileAtomically(path, *bytes);
}

}  // namespace articula::io
