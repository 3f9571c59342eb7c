// The structured-light codec interface. A codec states how many patterns a
// group has, generates the projector images, and decodes a group of camera
// frames into a projector column per camera pixel. Decoding is row-parallel
// (TBB) and does one virtual call per group, none per pixel.
#pragma once

#include <span>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "pipeline/core/status.h"

namespace articula::codec {

// Output of Decode, on the camera's raw (distorted) pixel grid. Buffers are
// reused when the caller passes the same object again.
struct DecodedGroup {
  cv::Mat1f column;   // projector column, px (pixel centres at integers); NaN where !mask
  cv::Mat1b texture;  // grey value the pixel would have under full illumination
  cv::Mat1b mask;     // 255 where the column was decoded, else 0
  // Signal strength in grey levels, in the units of the codec's threshold:
  // phase-shift codecs give the modulation hypot(2 I0 - I1 - I2, sqrt(3) (I1 - I2))
  // of their three-step set (3x the sinusoid's amplitude); gray gives
  // white minus black.
  cv::Mat1f quality;
};

class Codec {
 public:
  virtual ~Codec() = default;
  virtual const std::string& Name() const = 0;
  virtual int PatternCount() const = 0;
  virtual cv::Size ProjectorSize() const = 0;
  // PatternCount() 8-bit projector images, in projection order.
  virtual std::vector<cv::Mat1b> GeneratePatterns() const = 0;
  // frames: PatternCount() 8-bit grey images of one size, in projection order.
  // Fails (with a message naming the frame) on a wrong count, type or size.
  virtual Status Decode(std::span<const cv::Mat> frames, DecodedGroup* out) const = 0;

 protected:
  // Checks count, type and sizes of frames (errors name the frame) and sizes
  // out's maps to the frames, reusing their buffers.
  Status BeginDecode(std::span<const cv::Mat> frames, DecodedGroup* out) const;
};

}  // namespace articula::codec
