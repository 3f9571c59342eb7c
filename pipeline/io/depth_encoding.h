// The compact wire form of a depth field, for streaming at 40 Hz: depth only
// (x and y follow from z and the pinhole grid of Kc the field lies on:
// x = z (u - cx) / fx, y = z (v - cy) / fy), quantised to a fixed unit as
// 16-bit integers (0: not valid), each row coded as differences from its
// left neighbour and the whole compressed with zstd. The grey texture is a
// payload of its own (zstd too), so subscribers that need no texture can
// skip it. The header fields travel beside the payloads (in the daemon's
// protobuf header).
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "pipeline/core/depth_field.h"
#include "pipeline/core/status.h"

namespace articula::io {

struct DepthEncoding {
  int width = 0, height = 0;
  double z_unit_mm = 0.02;           // 16 bits of it reach 1310 mm
  double fx = 0, fy = 0, cx = 0, cy = 0;  // the pinhole grid (Kc)
};

// The depth payload of `depth` (points on the pinhole grid of `encoding`).
// Fails when a valid depth does not fit 16 bits of the unit.
Status EncodeDepth(const DepthField& depth, const DepthEncoding& encoding, std::vector<uint8_t>* payload);
// The texture payload.
Status EncodeTexture(const cv::Mat1b& texture, std::vector<uint8_t>* payload);

// The same, many times: its scratch buffers and zstd context are kept, so a
// stream of fields of one size allocates nothing after the first (payload
// vectors keep their capacity too).
class DepthEncoder {
 public:
  DepthEncoder();
  ~DepthEncoder();
  DepthEncoder(const DepthEncoder&) = delete;
  DepthEncoder& operator=(const DepthEncoder&) = delete;
  Status EncodeDepth(const DepthField& depth, const DepthEncoding& encoding, std::vector<uint8_t>* payload);
  Status EncodeTexture(const cv::Mat1b& texture, std::vector<uint8_t>* payload);

 private:
  Status Compress(const void* data, size_t size, std::vector<uint8_t>* out);
  void* cctx_;  // ZSTD_CCtx
  std::vector<uint16_t> coded_;
  std::vector<uint8_t> planes_;
};

// Back to a depth field: points, valid; texture if `texture_payload` is given
// (else all 0, so that every consumer of a DepthField still finds one);
// proj_column and quality are not carried.
Status DecodeDepth(const DepthEncoding& encoding, const std::vector<uint8_t>& depth_payload,
                   const std::vector<uint8_t>* texture_payload, DepthField* out);

}  // namespace articula::io
