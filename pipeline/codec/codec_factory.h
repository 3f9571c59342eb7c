// Creates codecs by name with their options; the one place that knows them all.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "pipeline/codec/codec.h"
#include "pipeline/core/status.h"

namespace articula::codec {

struct CodecOptions {
  std::string name = "ps3+2";
  cv::Size projector_size;  // from the calibration
  // Periods of the fine sinusoid across the projector width (ps3+2, ps2x3,
  // ps3); 0 picks the codec's default (16, 16, 1).
  int periods = 0;
  // Gray code bit frames (gray); the column needs ceil(log2(width)) bits and
  // the most significant `bits` of them are projected.
  int bits = 10;
  // Mask threshold on DecodedGroup::quality; negative picks the codec default
  // (phase shift: modulation 55; gray: white - black 20, as the SLStudio scanner).
  double threshold = -1.0;

  bool IsValid(std::string* error) const;
};

const std::vector<std::string>& CodecNames();  // "ps3+2", "ps2x3", "ps3", "gray"
Expected<std::unique_ptr<Codec>> CreateCodec(const CodecOptions& options);

}  // namespace articula::codec
