#include "pipeline/sim/pattern_renderer.h"

#include <cmath>
#include <limits>
#include <random>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace articula::sim {

namespace {

struct Surface {
  bool hit = false;
  bool lit = false;
  cv::Vec3d point;
  double albedo = 0, cos_incidence = 0;
  double u = 0, v = 0;  // projector coordinates
  int primitive = -1;
};

Surface Trace(const Scene& scene, const Calibration& c, const cv::Vec3d& ray) {
  Surface s;
  Hit hit;
  if (!scene.Intersect(cv::Vec3d(0, 0, 0), ray, 1e-9, 1e9, &hit)) return s;
  s.hit = true;
  s.point = hit.point;
  s.albedo = hit.albedo;
  s.primitive = hit.primitive;
  const cv::Vec3d xp = c.proj_from_cam_rotation * hit.point + c.proj_from_cam_translation_mm;
  if (xp[2] <= 0) return s;
  const cv::Matx33d& k = c.projector_matrix;
  s.u = (k(0, 0) * xp[0] + k(0, 1) * xp[1]) / xp[2] + k(0, 2);
  s.v = k(1, 1) * xp[1] / xp[2] + k(1, 2);
  if (s.u < -0.5 || s.v < -0.5 || s.u > c.projector_size.width - 0.5 || s.v > c.projector_size.height - 0.5) return s;
  const cv::Vec3d to_proj = c.ProjectorCentreInCam() - hit.point;
  s.cos_incidence = hit.normal.dot(cv::normalize(to_proj));
  if (s.cos_incidence <= 0) return s;
  Hit blocker;
  // Anything between the point and the projector casts a shadow.
  if (scene.Intersect(hit.point, to_proj, 1e-6, 1.0 - 1e-6, &blocker)) return s;
  s.lit = true;
  return s;
}

}  // namespace

float SamplePattern(const cv::Mat1b& p, double u, double v) {
  const double uc = std::clamp(u, 0.0, p.cols - 1.0), vc = std::clamp(v, 0.0, p.rows - 1.0);
  const int x0 = std::min(static_cast<int>(uc), p.cols - 2 >= 0 ? p.cols - 2 : 0);
  const int y0 = std::min(static_cast<int>(vc), p.rows - 2 >= 0 ? p.rows - 2 : 0);
  const double fx = uc - x0, fy = vc - y0;
  const int x1 = std::min(x0 + 1, p.cols - 1), y1 = std::min(y0 + 1, p.rows - 1);
  return static_cast<float>((1 - fy) * ((1 - fx) * p(y0, x0) + fx * p(y0, x1)) +
                            fy * ((1 - fx) * p(y1, x0) + fx * p(y1, x1)));
}

void MarkEdges(GroundTruth* gt) {
  // Discontinuities: a change of surface or a depth step of more than 3 mm
  // between 4-neighbours, or a lit/unlit border; widened by 2 px. Steps to
  // the right and downwards first (row-parallel), then both pixels of each.
  const int rows = gt->points_mm.rows, cols = gt->points_mm.cols;
  cv::Mat1b right(rows, cols, uint8_t{0}), down(rows, cols, uint8_t{0});
  const auto step = [&](int y0, int x0, int y1, int x1) {
    const float z0 = gt->points_mm(y0, x0)[2], z1 = gt->points_mm(y1, x1)[2];
    return gt->primitive(y0, x0) != gt->primitive(y1, x1) || !(std::abs(z0 - z1) <= 3.0f) ||
           gt->lit(y0, x0) != gt->lit(y1, x1);
  };
  tbb::parallel_for(tbb::blocked_range<int>(0, rows), [&](const tbb::blocked_range<int>& range) {
    for (int y = range.begin(); y != range.end(); ++y)
      for (int x = 0; x < cols; ++x) {
        if (x + 1 < cols) right(y, x) = step(y, x, y, x + 1);
        if (y + 1 < rows) down(y, x) = step(y, x, y + 1, x);
      }
  });
  cv::Mat1b border(rows, cols);
  tbb::parallel_for(tbb::blocked_range<int>(0, rows), [&](const tbb::blocked_range<int>& range) {
    for (int y = range.begin(); y != range.end(); ++y)
      for (int x = 0; x < cols; ++x) {
        const bool b = right(y, x) || (x > 0 && right(y, x - 1)) || down(y, x) || (y > 0 && down(y - 1, x));
        border(y, x) = b ? 255 : 0;
      }
  });
  cv::dilate(border, gt->edge, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(5, 5)));
}

double PixelVariance(const RenderOptions& o, double intensity) {
  return o.read_noise * o.read_noise + o.shot_noise * std::max(intensity, 0.0);
}

RenderedGroup RenderPatterns(const Scene& scene, const Calibration& c, const std::vector<cv::Mat1b>& patterns,
                             const RenderOptions& o) {
  const cv::Size size = c.camera_size;
  RenderedGroup out;

  // Rays of the raw (distorted) pixels.
  std::vector<cv::Point2f> raw;
  raw.reserve(size.area());
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) raw.emplace_back(static_cast<float>(x), static_cast<float>(y));
  std::vector<cv::Point2f> norm;
  cv::undistortPoints(raw, norm, c.camera_matrix, c.camera_distortion, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-10));

  std::vector<cv::Mat1f> clean;
  for (size_t i = 0; i < patterns.size(); ++i) clean.emplace_back(size, 0.0f);
  tbb::parallel_for(tbb::blocked_range<int>(0, size.height), [&](const tbb::blocked_range<int>& rows) {
    for (int y = rows.begin(); y != rows.end(); ++y) {
      for (int x = 0; x < size.width; ++x) {
        const cv::Point2f& n = norm[static_cast<size_t>(y) * size.width + x];
        const Surface s = Trace(scene, c, cv::Vec3d(n.x, n.y, 1.0));
        if (!s.hit) continue;
        for (size_t i = 0; i < patterns.size(); ++i) {
          const double p = s.lit ? SamplePattern(patterns[i], s.u, s.v) : 0.0;
          clean[i](y, x) = static_cast<float>(s.albedo * (o.ambient + o.projector_gain * s.cos_incidence * p / 255.0));
        }
      }
    }
  });
  for (size_t i = 0; i < patterns.size(); ++i) {
    cv::Mat1b frame(size);
    tbb::parallel_for(tbb::blocked_range<int>(0, size.height), [&](const tbb::blocked_range<int>& rows) {
      for (int y = rows.begin(); y != rows.end(); ++y) {
        std::mt19937_64 rng(o.seed * 0x9E3779B97F4A7C15ull + i * 1000003ull + static_cast<uint64_t>(y));
        std::normal_distribution<double> gauss(0.0, 1.0);
        for (int x = 0; x < size.width; ++x) {
          const double v = clean[i](y, x);
          frame(y, x) = cv::saturate_cast<uint8_t>(std::lround(v + std::sqrt(PixelVariance(o, v)) * gauss(rng)));
        }
      }
    });
    out.frames.push_back(frame);
  }

  // Ground truth on the pinhole grid.
  GroundTruth& gt = out.truth;
  gt.points_mm.create(size);
  gt.lit.create(size);
  gt.primitive.create(size);
  const cv::Matx33d kinv = c.camera_matrix.inv();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  tbb::parallel_for(tbb::blocked_range<int>(0, size.height), [&](const tbb::blocked_range<int>& rows) {
    for (int y = rows.begin(); y != rows.end(); ++y)
      for (int x = 0; x < size.width; ++x) {
        const Surface s = Trace(scene, c, kinv * cv::Vec3d(x, y, 1.0));
        gt.points_mm(y, x) = s.hit ? cv::Vec3f(s.point) : cv::Vec3f(nan, nan, nan);
        gt.lit(y, x) = s.lit ? 255 : 0;
        gt.primitive(y, x) = s.primitive;
      }
  });
  MarkEdges(&gt);
  return out;
}

}  // namespace articula::sim
