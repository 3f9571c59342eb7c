#include "pipeline/io/depth_encoding.h"

#include <cmath>
#include <limits>
#include <string>

#include <zstd.h>

namespace articula::io {

namespace {

constexpr int kZstdLevel = 1;  // fast: the output thread codes 40 fields a second

Status Decompress(const std::vector<uint8_t>& in, void* data, size_t size, const char* what) {
  const unsigned long long expected = ZSTD_getFrameContentSize(in.data(), in.size());
  if (expected != size)
    return Status::Error(std::string("depth encoding: the ") + what + " payload holds " +
                         (expected == ZSTD_CONTENTSIZE_ERROR || expected == ZSTD_CONTENTSIZE_UNKNOWN
                              ? std::string("no zstd frame of known size")
                              : std::to_string(expected) + " bytes") +
                         ", expected " + std::to_string(size));
  const size_t n = ZSTD_decompress(data, size, in.data(), in.size());
  if (ZSTD_isError(n) || n != size)
    return Status::Error(std::string("depth encoding: the ") + what + " payload is corrupt");
  return Status::Ok();
}

bool Checked(const DepthEncoding& e, std::string* error) {
  if (e.width <= 0 || e.height <= 0 || e.width > 16384 || e.height > 16384) {
    *error = "depth encoding: size " + std::to_string(e.width) + "x" + std::to_string(e.height) + " is not 1..16384";
    return false;
  }
  if (!(e.z_unit_mm > 0) || !(e.fx > 0) || !(e.fy > 0)) {
    *error = "depth encoding: z_unit_mm, fx and fy must be positive";
    return false;
  }
  return true;
}

}  // namespace

DepthEncoder::DepthEncoder() : cctx_(ZSTD_createCCtx()) {}
DepthEncoder::~DepthEncoder() { ZSTD_freeCCtx(static_cast<ZSTD_CCtx*>(cctx_)); }

Status DepthEncoder::Compress(const void* data, size_t size, std::vector<uint8_t>* out) {
  if (!cctx_) return Status::Error("depth encoding: zstd could not create a context");
  out->resize(ZSTD_compressBound(size));
  const size_t n = ZSTD_compressCCtx(static_cast<ZSTD_CCtx*>(cctx_), out->data(), out->size(), data, size, kZstdLevel);
  if (ZSTD_isError(n)) return Status::Error(std::string("depth encoding: zstd: ") + ZSTD_getErrorName(n));
  out->resize(n);
  return Status::Ok();
}

Status EncodeDepth(const DepthField& depth, const DepthEncoding& e, std::vector<uint8_t>* payload) {
  return DepthEncoder().EncodeDepth(depth, e, payload);
}

Status EncodeTexture(const cv::Mat1b& texture, std::vector<uint8_t>* payload) {
  return DepthEncoder().EncodeTexture(texture, payload);
}

Status DepthEncoder::EncodeDepth(const DepthField& depth, const DepthEncoding& e, std::vector<uint8_t>* payload) {
  std::string error;
  if (!Checked(e, &error)) return Status::Error(error);
  if (depth.width() != e.width || depth.height() != e.height)
    return Status::Error("depth encoding: the field is " + std::to_string(depth.width()) + "x" +
                         std::to_string(depth.height()) + ", the encoding " + std::to_string(e.width) + "x" +
                         std::to_string(e.height));
  std::vector<uint16_t>& coded = coded_;
  coded.resize(static_cast<size_t>(e.width) * e.height);
  const double inv = 1.0 / e.z_unit_mm;
  for (int y = 0; y < e.height; ++y) {
    const cv::Vec3f* p = depth.points_mm.ptr<cv::Vec3f>(y);
    const uint8_t* v = depth.valid.ptr<uint8_t>(y);
    uint16_t* out = &coded[static_cast<size_t>(y) * e.width];
    uint16_t left = 0;
    for (int x = 0; x < e.width; ++x) {
      uint16_t q = 0;
      if (v[x]) {
        const double units = std::round(p[x][2] * inv);
        if (!(units >= 1 && units <= std::numeric_limits<uint16_t>::max()))
          return Status::Error("depth encoding: depth " + std::to_string(p[x][2]) + " mm at pixel (" + std::to_string(x) +
                               ", " + std::to_string(y) + ") does not fit 16 bits of " + std::to_string(e.z_unit_mm) +
                               " mm");
        q = static_cast<uint16_t>(units);
      }
      // The difference from the left neighbour, zigzagged (0, -1, 1, -2 ...
      // to 0, 1, 2, 3 ...) so that small steps either way are small numbers.
      const int16_t d = static_cast<int16_t>(static_cast<uint16_t>(q - left));  // modulo 2^16
      out[x] = static_cast<uint16_t>((static_cast<uint16_t>(d) << 1) ^ static_cast<uint16_t>(d >> 15));
      left = q;
    }
  }
  // Low bytes, then high bytes: each plane's statistics are its own (the
  // high bytes are nearly all 0), which zstd's entropy stage then uses.
  std::vector<uint8_t>& planes = planes_;
  planes.resize(coded.size() * 2);
  for (size_t i = 0; i < coded.size(); ++i) {
    planes[i] = static_cast<uint8_t>(coded[i] & 0xff);
    planes[coded.size() + i] = static_cast<uint8_t>(coded[i] >> 8);
  }
  return Compress(planes.data(), planes.size(), payload);
}

Status DepthEncoder::EncodeTexture(const cv::Mat1b& texture, std::vector<uint8_t>* payload) {
  const cv::Mat1b t = texture.isContinuous() ? texture : texture.clone();
  return Compress(t.data, t.total(), payload);
}

Status DecodeDepth(const DepthEncoding& e, const std::vector<uint8_t>& depth_payload,
                   const std::vector<uint8_t>* texture_payload, DepthField* out) {
  std::string error;
  if (!Checked(e, &error)) return Status::Error(error);
  const size_t pixels = static_cast<size_t>(e.width) * e.height;
  std::vector<uint8_t> planes(2 * pixels);
  if (Status s = Decompress(depth_payload, planes.data(), planes.size(), "depth"); !s) return s;
  std::vector<uint16_t> coded(pixels);
  for (size_t i = 0; i < pixels; ++i) {
    const uint16_t zz = static_cast<uint16_t>(planes[i] | (planes[pixels + i] << 8));
    coded[i] = static_cast<uint16_t>((zz >> 1) ^ static_cast<uint16_t>(-(zz & 1)));  // un-zigzag
  }
  out->points_mm.create(e.height, e.width);
  out->valid.create(e.height, e.width);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int y = 0; y < e.height; ++y) {
    const uint16_t* in = &coded[static_cast<size_t>(y) * e.width];
    cv::Vec3f* p = out->points_mm.ptr<cv::Vec3f>(y);
    uint8_t* v = out->valid.ptr<uint8_t>(y);
    uint16_t q = 0;
    const double ry = (y - e.cy) / e.fy;
    for (int x = 0; x < e.width; ++x) {
      q = static_cast<uint16_t>(q + in[x]);
      if (q == 0) {
        p[x] = cv::Vec3f(nan, nan, nan);
        v[x] = 0;
        continue;
      }
      const double z = q * e.z_unit_mm;
      p[x] = cv::Vec3f(static_cast<float>(z * (x - e.cx) / e.fx), static_cast<float>(z * ry), static_cast<float>(z));
      v[x] = 255;
    }
  }
  out->proj_column.release();
  out->quality.release();
  if (!texture_payload) {
    out->texture.create(e.height, e.width);
    out->texture.setTo(0);
    return Status::Ok();
  }
  out->texture.create(e.height, e.width);
  return Decompress(*texture_payload, out->texture.data, out->texture.total(), "texture");
}

}  // namespace articula::io
