#include "pipeline/io/npy.h"

#include <bit>
#include <cstring>
#include <sstream>
#include <vector>

#include "pipeline/io/atomic_file.h"
#include "pipeline/io/file_bytes.h"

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

Expected<cv::Mat> ReadNpy(const std::string& path) {
  Expected<std::string> read = ReadFileBytes(path, "the NumPy array file");
  if (!read) return read.status();
  const std::string& bytes = *read;
  const auto bad = [&](const std::string& what) { return Status::Error(path + ": not a NumPy array file (" + what + ")"); };
  if (bytes.size() < 10 || bytes.compare(0, 6, "\x93NUMPY") != 0 || bytes[6] != 1) return bad("expected version 1.0 magic");
  const size_t len = static_cast<unsigned char>(bytes[8]) | (static_cast<size_t>(static_cast<unsigned char>(bytes[9])) << 8);
  if (bytes.size() < 10 + len) return bad("header cut short");
  const std::string header = bytes.substr(10, len);
  int depth = -1;
  for (const auto& [descr, d] : {std::pair<const char*, int>{"'|u1'", CV_8U}, {"'<u2'", CV_16U}, {"'<f4'", CV_32F}, {"'<f8'", CV_64F}})
    if (header.find(descr) != std::string::npos) depth = d;
  if (depth < 0) return bad("unsupported dtype");
  if (header.find("'fortran_order': False") == std::string::npos) return bad("expected C order");
  const size_t open = header.find("'shape': ("), close = header.find(')', open);
  if (open == std::string::npos || close == std::string::npos) return bad("no shape");
  std::vector<int> dims;
  std::stringstream shape(header.substr(open + 10, close - open - 10));
  for (std::string item; std::getline(shape, item, ',');)
    if (item.find_first_not_of(' ') != std::string::npos) dims.push_back(std::stoi(item));
  if (dims.size() < 2 || dims.size() > 3 || dims[0] <= 0 || dims[1] <= 0) return bad("expected 2 or 3 dimensions");
  const int channels = dims.size() == 3 ? dims[2] : 1;
  if (channels < 1 || channels > CV_CN_MAX) return bad("bad channel count");
  cv::Mat m(dims[0], dims[1], CV_MAKETYPE(depth, channels));
  const size_t need = m.total() * m.elemSize();
  if (bytes.size() - 10 - len != need) return bad("data size does not match the shape");
  std::memcpy(m.data, bytes.data() + 10 + len, need);
  return m;
}

}  // namespace articula::io
