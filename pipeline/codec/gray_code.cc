#include "pipeline/codec/gray_code.h"

#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace articula::codec {

int GrayCode::ColumnBits(int projector_width) {
  int bits = 0;
  while ((1 << bits) < projector_width) ++bits;
  return bits;
}

GrayCode::GrayCode(cv::Size projector, int bits, double threshold)
    : projector_(projector), bits_(bits), column_bits_(ColumnBits(projector.width)),
      threshold_(static_cast<float>(threshold)) {}

std::vector<cv::Mat1b> GrayCode::GeneratePatterns() const {
  std::vector<cv::Mat1b> patterns;
  patterns.push_back(cv::Mat1b(projector_, uint8_t{255}));
  patterns.push_back(cv::Mat1b(projector_, uint8_t{0}));
  for (int j = 0; j < bits_; ++j) {
    const int bit = column_bits_ - 1 - j;
    cv::Mat1b row(1, projector_.width);
    for (int x = 0; x < projector_.width; ++x) {
      const unsigned gray = static_cast<unsigned>(x) ^ (static_cast<unsigned>(x) >> 1);
      row(0, x) = ((gray >> bit) & 1u) ? 255 : 0;
    }
    cv::Mat1b pattern;
    cv::repeat(row, projector_.height, 1, pattern);
    patterns.push_back(pattern);
  }
  return patterns;
}

Status GrayCode::Decode(std::span<const cv::Mat> frames, DecodedGroup* out) const {
  if (Status s = BeginDecode(frames, out); !s) return s;
  const cv::Size size = frames[0].size();

  const int bits = bits_;
  const int shift = column_bits_ - bits_;
  const float stripe = static_cast<float>(1 << shift);
  const float centre = (stripe - 1.0f) * 0.5f;
  const int threshold = static_cast<int>(std::floor(threshold_));  // integer data: > t  <=>  > floor(t)
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float width = static_cast<float>(projector_.width);

  tbb::parallel_for(tbb::blocked_range<int>(0, size.height), [&](const tbb::blocked_range<int>& rows) {
    const uint8_t* f[2 + 32];
    for (int y = rows.begin(); y != rows.end(); ++y) {
      for (int i = 0; i < 2 + bits; ++i) f[i] = frames[i].ptr<uint8_t>(y);
      float* column = out->column.ptr<float>(y);
      uint8_t* texture = out->texture.ptr<uint8_t>(y);
      uint8_t* mask = out->mask.ptr<uint8_t>(y);
      float* quality = out->quality.ptr<float>(y);
      for (int x = 0; x < size.width; ++x) {
        const int white = f[0][x], black = f[1][x];
        const int twice_mid = white + black;
        // Gray to binary on the fly: binary bit = previous binary bit XOR gray bit.
        unsigned binary = 0, prev = 0;
        // Every bit frame lies between black and white (a blurred stripe edge
        // in between); one outside by more than the slack saw another surface
        // than the white and black frames did: the scene moved in the group.
        const int slack = kConsistencySlack + (white - black) / 8;
        bool consistent = true;
        for (int j = 0; j < bits; ++j) {
          const int v = f[2 + j][x];
          const unsigned lit = (2 * v > twice_mid) ? 1u : 0u;
          consistent &= v >= black - slack && v <= white + slack;
          prev ^= lit;
          binary = (binary << 1) | prev;
        }
        const float col = static_cast<float>(binary) * stripe + centre;
        const bool ok = white - black > threshold && col < width && consistent;
        column[x] = ok ? col : nan;
        mask[x] = ok ? 255 : 0;
        quality[x] = static_cast<float>(white - black);
        texture[x] = static_cast<uint8_t>(white);
      }
    }
  });
  return Status::Ok();
}

}  // namespace articula::codec
