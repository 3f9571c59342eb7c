#include "pipeline/preprocess/hole_fill.h"

#include <algorithm>
#include <atomic>
#include <cmath>

#include <Eigen/Dense>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace articula::preprocess {

namespace {

// The least-squares polynomial of `degree` through (u, z), evaluated at
// [start, end); false when the samples do not determine it well.
template <typename Matrix, typename Vector>
bool FitPolynomialWith(const std::vector<double>& u, const std::vector<double>& z, int degree, int start, int end,
                       std::vector<double>* out) {
  const int n = static_cast<int>(u.size());
  if (n < degree + 2) return false;
  const double mid = 0.5 * (u.front() + u.back()), half = std::max(1.0, 0.5 * (u.back() - u.front()));
  Matrix a(n, degree + 1);
  Vector b(n);
  for (int i = 0; i < n; ++i) {
    const double t = (u[static_cast<size_t>(i)] - mid) / half;  // in [-1, 1]: well conditioned
    double p = 1;
    for (int j = 0; j <= degree; ++j, p *= t) a(i, j) = p;
    b(i) = z[static_cast<size_t>(i)];
  }
  const Eigen::ColPivHouseholderQR<Matrix> qr(a);
  if (qr.rank() < degree + 1) return false;
  const Vector c = qr.solve(b);
  out->clear();
  for (int x = start; x < end; ++x) {
    const double t = (x - mid) / half;
    double p = 1, s = 0;
    for (int j = 0; j <= degree; ++j, p *= t) s += c(j) * p;
    out->push_back(s);
  }
  return true;
}

// The same, on the stack for the default options' sizes (two flanks of 12,
// degree 9): no allocation per gap.
bool FitPolynomial(const std::vector<double>& u, const std::vector<double>& z, int degree, int start, int end,
                   std::vector<double>* out) {
  constexpr int kRows = 32, kCols = 16;
  if (u.size() <= kRows && degree + 1 <= kCols)
    return FitPolynomialWith<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kRows, kCols>,
                             Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kRows, 1>>(u, z, degree, start, end, out);
  return FitPolynomialWith<Eigen::MatrixXd, Eigen::VectorXd>(u, z, degree, start, end, out);
}

}  // namespace

bool HoleFillOptions::IsValid(std::string* error) const {
  if (max_gap_px < 1) {
    *error = "hole fill: max_gap_px must be at least 1, got " + std::to_string(max_gap_px);
    return false;
  }
  if (!(max_step_mm > 0)) {
    *error = "hole fill: max_step_mm must be positive, got " + std::to_string(max_step_mm);
    return false;
  }
  if (flank_px < 2 || flank_px > 64) {
    *error = "hole fill: flank_px must be 2..64, got " + std::to_string(flank_px);
    return false;
  }
  if (!(max_bulge > 0)) {
    *error = "hole fill: max_bulge must be positive, got " + std::to_string(max_bulge);
    return false;
  }
  for (int d : degrees) {
    if (d < 1 || 2 * flank_px < d + 2) {
      *error = "hole fill: each degree must be 1.." + std::to_string(2 * flank_px - 2) +
               " (the two flanks' 2 * flank_px pixels determine at most that), got " + std::to_string(d);
      return false;
    }
  }
  return true;
}

Status FillHoles(const cv::Matx33d& k, const HoleFillOptions& options, DepthField* depth, HoleFillResult* result,
                 const cv::Mat1b& region) {
  std::string error;
  if (!options.IsValid(&error)) return Status::Error(error);
  const int w = depth->width(), h = depth->height();
  if (depth->valid.size() != depth->points_mm.size())
    return Status::Error("hole fill: the depth field's valid mask and points differ in size");
  if (!region.empty() && region.size() != depth->points_mm.size())
    return Status::Error("hole fill: the region is " + std::to_string(region.cols) + "x" + std::to_string(region.rows) +
                         ", expected the depth field's " + std::to_string(w) + "x" + std::to_string(h));
  const bool texture = depth->texture.size() == depth->points_mm.size();
  const double fx = k(0, 0), fy = k(1, 1), cx = k(0, 2), cy = k(1, 2);
  result->filled.create(h, w);
  result->filled_pixels = 0;
  result->gaps = 0;

  // Rows are independent (a gap lies inside its row): filled in parallel,
  // the counts summed once per block of rows.
  std::atomic<int> filled_pixels{0}, gaps{0}, smoothed{0};
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 8), [&](const tbb::blocked_range<int>& range) {
    thread_local std::vector<double> fu, fz, fit;  // scratch: no allocation once grown
    int filled_here = 0, gaps_here = 0, smoothed_here = 0;
    for (int y = range.begin(); y < range.end(); ++y) {
      cv::Vec3f* p = depth->points_mm.ptr<cv::Vec3f>(y);
      uint8_t* v = depth->valid.ptr<uint8_t>(y);
      uint8_t* f = result->filled.ptr<uint8_t>(y);
      std::fill_n(f, w, uint8_t{0});
      uint8_t* t = texture ? depth->texture.ptr<uint8_t>(y) : nullptr;
      const uint8_t* r = region.empty() ? nullptr : region.ptr<uint8_t>(y);
      // Pass 1: linear interpolation of z (and grey) across each gap that
      // qualifies.
      for (int x = 0; x < w;) {
        if (v[x] != 0) {
          ++x;
          continue;
        }
        const int start = x;
        while (x < w && v[x] == 0) ++x;
        const int end = x;  // the gap is [start, end)
        if (start == 0 || end == w || end - start > options.max_gap_px) continue;
        const double z0 = p[start - 1][2], z1 = p[end][2];
        if (std::abs(z1 - z0) > options.max_step_mm) continue;
        bool inside = true;
        for (int u = start; r && u < end && inside; ++u) inside = r[u] != 0;
        if (!inside) continue;
        const double g0 = t ? t[start - 1] : 0, g1 = t ? t[end] : 0;
        for (int u = start; u < end; ++u) {
          const double a = static_cast<double>(u - start + 1) / (end - start + 1);
          const double zu = z0 + a * (z1 - z0);
          p[u] = cv::Vec3f(static_cast<float>(zu * (u - cx) / fx), static_cast<float>(zu * (y - cy) / fy),
                           static_cast<float>(zu));
          if (t) t[u] = static_cast<uint8_t>(std::lround(g0 + a * (g1 - g0)));
          v[u] = 255;
          f[u] = 255;
        }
        filled_here += end - start;
        ++gaps_here;
        // Pass 2: the measured flanks, and the polynomial of the highest
        // degree they support that stays near the chord.
        fu.clear();
        fz.clear();
        for (int u = start - 1; u >= 0 && u >= start - options.flank_px && v[u] && !f[u]; --u) {
          fu.insert(fu.begin(), u);
          fz.insert(fz.begin(), p[u][2]);
        }
        const int left = static_cast<int>(fu.size());
        for (int u = end; u < w && u < end + options.flank_px && v[u]; ++u) {
          fu.push_back(u);
          fz.push_back(p[u][2]);
        }
        const int right = static_cast<int>(fu.size()) - left;
        const double length_mm = (end - start + 1) * 0.5 * (z0 + z1) / fx;
        for (int d : options.degrees) {
          // Both sides must take part, each with at least half the terms.
          if (std::min(left, right) < (d + 2) / 2 + 1) continue;
          if (!FitPolynomial(fu, fz, d, start, end, &fit)) continue;
          double bulge = 0;
          for (int u = start; u < end; ++u)
            bulge = std::max(bulge, std::abs(fit[static_cast<size_t>(u - start)] - p[u][2]));
          if (bulge > options.max_bulge * length_mm) continue;
          for (int u = start; u < end; ++u) {
            const double zu = fit[static_cast<size_t>(u - start)];
            p[u] = cv::Vec3f(static_cast<float>(zu * (u - cx) / fx), static_cast<float>(zu * (y - cy) / fy),
                             static_cast<float>(zu));
          }
          ++smoothed_here;
          break;
        }
      }
    }
    filled_pixels += filled_here;
    gaps += gaps_here;
    smoothed += smoothed_here;
  });
  result->filled_pixels = filled_pixels;
  result->gaps = gaps;
  result->smoothed = smoothed;
  return Status::Ok();
}

}  // namespace articula::preprocess
