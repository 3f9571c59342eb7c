#include "pipeline/triangulate/triangulator.h"

#include <cmath>
#include <limits>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace articula {

bool Triangulator::Options::IsValid(std::string* error) const {
  if (!(min_ray_plane_angle_deg >= 0 && min_ray_plane_angle_deg < 90)) {
    if (error) *error = "triangulator: min_ray_plane_angle_deg must be in [0, 90)";
    return false;
  }
  if (!(max_column_step_px > 0)) {
    if (error) *error = "triangulator: max_column_step_px must be positive";
    return false;
  }
  if (!(projector_row_margin_px >= 0)) {
    if (error) *error = "triangulator: projector_row_margin_px must be >= 0";
    return false;
  }
  return true;
}

Expected<Triangulator> Triangulator::Create(const Calibration& calibration, const Options& options) {
  if (Status s = calibration.Validate(); !s) return s;
  std::string error;
  if (!options.IsValid(&error)) return Status::Error(error);

  Triangulator t;
  t.calibration_ = calibration;
  t.options_ = options;
  const cv::Size size = calibration.camera_size;
  const cv::Matx33d& kp = calibration.projector_matrix;
  const cv::Matx33d& r = calibration.proj_from_cam_rotation;
  t.t_ = calibration.proj_from_cam_translation_mm;
  t.kp00_ = kp(0, 0);
  t.kp01_ = kp(0, 1);
  t.kp02_ = kp(0, 2);
  t.kp11_ = kp(1, 1);
  t.kp12_ = kp(1, 2);
  t.a_dot_t_ = t.kp00_ * t.t_[0] + t.kp01_ * t.t_[1] + t.kp02_ * t.t_[2];
  t.kc_inv_ = calibration.camera_matrix.inv();
  const double s = std::sin(options.min_ray_plane_angle_deg * CV_PI / 180.0);
  t.sin2_min_angle_ = s * s;

  t.den_a_.create(size);
  t.rd_y_.create(size);
  t.rd_z_.create(size);
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) {
      const cv::Vec3d d = t.kc_inv_ * cv::Vec3d(x, y, 1.0);
      const cv::Vec3d rd = r * d;
      t.den_a_(y, x) = static_cast<float>(t.kp00_ * rd[0] + t.kp01_ * rd[1] + t.kp02_ * rd[2]);
      t.rd_y_(y, x) = static_cast<float>(rd[1]);
      t.rd_z_(y, x) = static_cast<float>(rd[2]);
    }
  }

  t.resample_ = calibration.HasCameraDistortion();
  if (t.resample_) {
    cv::Mat map_x, map_y;
    cv::initUndistortRectifyMap(calibration.camera_matrix, calibration.camera_distortion, cv::noArray(),
                                calibration.camera_matrix, size, CV_32FC1, map_x, map_y);
    cv::convertMaps(map_x, map_y, t.map_fixed_, t.map_interp_, CV_16SC2);
  }
  return t;
}

Status Triangulator::Triangulate(codec::DecodedGroup* decoded_in, DepthField* out) const {
  codec::DecodedGroup& decoded = *decoded_in;
  const cv::Size size = calibration_.camera_size;
  if (decoded.column.size() != size || decoded.mask.size() != size || decoded.texture.size() != size ||
      decoded.quality.size() != size)
    return Status::Error("triangulator: decoded maps are " + std::to_string(decoded.column.cols) + "x" +
                         std::to_string(decoded.column.rows) + ", the calibration's camera is " +
                         std::to_string(size.width) + "x" + std::to_string(size.height));
  if (resample_) {
    // Columns of undecoded pixels are NaN, so a blend with one is NaN; the
    // mask is resampled with the same weights and must come out fully set.
    cv::remap(decoded.column, out->proj_column, map_fixed_, map_interp_, cv::INTER_LINEAR,
              cv::BORDER_CONSTANT, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
    thread_local cv::Mat1b raw_mask;
    MaskForResampling(decoded, &raw_mask);
    cv::remap(raw_mask, out->valid, map_fixed_, map_interp_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
    cv::remap(decoded.texture, out->texture, map_fixed_, map_interp_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
    cv::remap(decoded.quality, out->quality, map_fixed_, map_interp_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
  } else {
    cv::swap(out->proj_column, decoded.column);
    cv::swap(out->valid, decoded.mask);
    cv::swap(out->texture, decoded.texture);
    cv::swap(out->quality, decoded.quality);
  }
  out->points_mm.create(size);
  tbb::parallel_for(tbb::blocked_range<int>(0, size.height),
                    [&](const tbb::blocked_range<int>& rows) { IntersectRows(rows.begin(), rows.end(), out); });
  return Status::Ok();
}

void Triangulator::MaskForResampling(const codec::DecodedGroup& decoded, cv::Mat1b* mask) const {
  const cv::Size size = decoded.mask.size();
  mask->create(size);
  const float col_max = static_cast<float>(calibration_.projector_size.width) - 0.5f;
  const float step = static_cast<float>(options_.max_column_step_px);
  tbb::parallel_for(tbb::blocked_range<int>(0, size.height), [&](const tbb::blocked_range<int>& rows) {
    for (int y = rows.begin(); y != rows.end(); ++y) {
      const uint8_t* m = decoded.mask.ptr<uint8_t>(y);
      const float* c = decoded.column.ptr<float>(y);
      const float* below = y + 1 < size.height ? decoded.column.ptr<float>(y + 1) : nullptr;
      const uint8_t* mbelow = y + 1 < size.height ? decoded.mask.ptr<uint8_t>(y + 1) : nullptr;
      uint8_t* out = mask->ptr<uint8_t>(y);
      for (int x = 0; x < size.width; ++x) {
        bool ok = m[x] && c[x] >= -0.5f && c[x] <= col_max;
        // Marking the left/top pixel of every jumping pair is enough: each
        // 2x2 interpolation cell containing the pair contains that pixel.
        if (ok && x + 1 < size.width && m[x + 1] && !(std::abs(c[x + 1] - c[x]) <= step)) ok = false;
        if (ok && below && mbelow[x] && !(std::abs(below[x] - c[x]) <= step)) ok = false;
        out[x] = ok ? 255 : 0;
      }
    }
  });
}

namespace {

struct RowTerms {
  const float* up;
  const float* den_a;
  const float* rd_y;
  const float* rd_z;
};

}  // namespace

void Triangulator::IntersectRows(int row_begin, int row_end, DepthField* out) const {
  constexpr int kBlock = 256;
  const int width = calibration_.camera_size.width;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float kp00 = static_cast<float>(kp00_), kp01 = static_cast<float>(kp01_);
  const float kp02 = static_cast<float>(kp02_), kp11 = static_cast<float>(kp11_), kp12 = static_cast<float>(kp12_);
  const float tz = static_cast<float>(t_[2]), ty = static_cast<float>(t_[1]);
  const float a_dot_t = static_cast<float>(a_dot_t_);
  const float n_fixed2 = kp00 * kp00 + kp01 * kp01;
  const float sin2 = static_cast<float>(sin2_min_angle_);
  const float col_max = static_cast<float>(calibration_.projector_size.width) - 0.5f;
  const float margin = static_cast<float>(options_.projector_row_margin_px);
  const float row_min = -0.5f - margin;
  const float row_max = static_cast<float>(calibration_.projector_size.height) - 0.5f + margin;
  const float ki00 = static_cast<float>(kc_inv_(0, 0)), ki01 = static_cast<float>(kc_inv_(0, 1));
  const float ki02 = static_cast<float>(kc_inv_(0, 2)), ki11 = static_cast<float>(kc_inv_(1, 1));
  const float ki12 = static_cast<float>(kc_inv_(1, 2));

  float depth[kBlock], xs[kBlock];
  uint8_t ok[kBlock];
  for (int y = row_begin; y < row_end; ++y) {
    const RowTerms row{out->proj_column.ptr<float>(y), den_a_.ptr<float>(y), rd_y_.ptr<float>(y), rd_z_.ptr<float>(y)};
    uint8_t* valid = out->valid.ptr<uint8_t>(y);
    cv::Vec3f* p = out->points_mm.ptr<cv::Vec3f>(y);
    const float yn = ki11 * static_cast<float>(y) + ki12;
    const float xrow = ki01 * static_cast<float>(y) + ki02;
    for (int x0 = 0; x0 < width; x0 += kBlock) {
      const int n = std::min(kBlock, width - x0);
      // Vectorised: depth and validity for the block.
      for (int k = 0; k < n; ++k) {
        const int x = x0 + k;
        const float u = row.up[x];
        const float rdz = row.rd_z[x];
        const float den = row.den_a[x] - u * rdz;
        const float s = (u * tz - a_dot_t) / den;  // depth along the ray, z = s
        const float c = kp02 - u;
        const float n2 = n_fixed2 + c * c;
        const float xn = ki00 * static_cast<float>(x) + xrow;
        const float d2 = xn * xn + yn * yn + 1.0f;
        const float pz = s * rdz + tz;
        const float prow = kp11 * (s * row.rd_y[x] + ty) / pz + kp12;
        // Bitwise & keeps it branch-free; NaN columns fail every comparison.
        ok[k] = (valid[x] == 255) & (u >= -0.5f) & (u <= col_max) & (den * den >= sin2 * n2 * d2) & (s > 0.0f) &
                (pz > 0.0f) & (prow >= row_min) & (prow <= row_max);
        depth[k] = s;
        xs[k] = xn;
      }
      for (int k = 0; k < n; ++k) {
        const float s = depth[k];
        p[x0 + k] = ok[k] ? cv::Vec3f(s * xs[k], s * yn, s) : cv::Vec3f(nan, nan, nan);
        valid[x0 + k] = ok[k] ? 255 : 0;
      }
    }
  }
}

}  // namespace articula
