// "gray": SLStudio's Gray-code sequence. Frame 0 all white, frame 1 all black,
// then `bits` frames carrying the most significant bits (most significant
// first) of the reflected binary Gray code of the projector column, a column
// index having ceil(log2(W)) bits. A pixel is lit in a bit frame when it is
// closer to the white frame than to the black one; pixels where white minus
// black is not above the threshold (20) are masked, and so are pixels with a
// bit frame outside [black - slack, white + slack], slack = 6 + (white -
// black) / 8 grey levels (about 4 sigma of camera noise plus an eighth of the
// contrast): those saw a different surface in some frame, the scene having
// moved during the group's 12 frames.
//
// The top `bits` bits of gray(x) are gray(x >> m), m = ceil(log2 W) - bits, so
// decoding gives the stripe b = x >> m, 2^m columns wide. The column reported
// is the stripe centre b * 2^m + (2^m - 1) / 2 (for the shared data: 2b + 0.5),
// the unbiased estimate: its error is uniform over +-2^(m-1) columns.
// Texture is the white frame.
#pragma once

#include "pipeline/codec/codec.h"

namespace articula::codec {

class GrayCode final : public Codec {
 public:
  static constexpr int kDefaultBits = 10;
  static constexpr double kDefaultThreshold = 20.0;
  static constexpr int kConsistencySlack = 6;

  GrayCode(cv::Size projector, int bits, double threshold);
  const std::string& Name() const override { return name_; }
  int PatternCount() const override { return 2 + bits_; }
  cv::Size ProjectorSize() const override { return projector_; }
  std::vector<cv::Mat1b> GeneratePatterns() const override;
  Status Decode(std::span<const cv::Mat> frames, DecodedGroup* out) const override;

  // Bits needed to index every projector column: ceil(log2(width)).
  static int ColumnBits(int projector_width);

 private:
  std::string name_ = "gray";
  cv::Size projector_;
  int bits_;
  int column_bits_;
  float threshold_;
};

}  // namespace articula::codec
