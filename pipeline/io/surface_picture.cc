#include "pipeline/io/surface_picture.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "pipeline/io/atomic_file.h"

namespace articula::io {

cv::Mat3b RenderSurfacePicture(const DepthField& depth) {
  const int w = depth.width(), h = depth.height();
  cv::Mat3b out(h, w, cv::Vec3b(40, 30, 25));
  // Depth range from the 2nd and 98th percentiles, robust to outliers.
  std::vector<float> zs;
  zs.reserve(depth.CountValid());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (depth.valid(y, x)) zs.push_back(depth.points_mm(y, x)[2]);
  if (zs.empty()) return out;
  auto pct = [&](double q) {
    auto it = zs.begin() + static_cast<std::ptrdiff_t>(q * (zs.size() - 1));
    std::nth_element(zs.begin(), it, zs.end());
    return *it;
  };
  const float z_near = pct(0.02), z_far = std::max(pct(0.98), z_near + 1.0f);
  const cv::Vec3f light = cv::normalize(cv::Vec3f(-0.4f, -0.5f, -1.0f));
  auto at = [&](int y, int x, cv::Vec3f* p) {
    if (x < 0 || y < 0 || x >= w || y >= h || !depth.valid(y, x)) return false;
    *p = depth.points_mm(y, x);
    return true;
  };
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      cv::Vec3f c;
      if (!at(y, x, &c)) continue;
      cv::Vec3f l, r, u, d;
      const cv::Vec3f dx = at(y, x + 1, &r) ? (at(y, x - 1, &l) ? r - l : r - c) : (at(y, x - 1, &l) ? c - l : cv::Vec3f());
      const cv::Vec3f dy = at(y + 1, x, &d) ? (at(y - 1, x, &u) ? d - u : d - c) : (at(y - 1, x, &u) ? c - u : cv::Vec3f());
      cv::Vec3f n = dy.cross(dx);  // points toward the camera (-z) for a front-facing surface
      const float len = static_cast<float>(cv::norm(n));
      float shade = 0.6f;
      if (len > 0) shade = std::max(0.0f, (n / len).dot(light));
      const float t = std::clamp((c[2] - z_near) / (z_far - z_near), 0.0f, 1.0f);
      const float v = (0.12f + 0.88f * shade) * (1.0f - 0.35f * t);
      out(y, x) = cv::Vec3b(cv::saturate_cast<uint8_t>(255 * v * 0.86f), cv::saturate_cast<uint8_t>(255 * v * 0.93f),
                            cv::saturate_cast<uint8_t>(255 * v));
    }
  }
  return out;
}

Status WriteSurfacePng(const DepthField& depth, const std::string& path) {
  AtomicFile file(path);
  bool ok = false;
  try {
    ok = cv::imwrite(file.temp_path(), RenderSurfacePicture(depth));
  } catch (const cv::Exception&) {
    ok = false;
  }
  if (!ok) return Status::Error(path + ": cannot write picture");
  return file.Commit();
}

}  // namespace articula::io
