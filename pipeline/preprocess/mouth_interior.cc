#include "pipeline/preprocess/mouth_interior.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace articula::preprocess {

namespace {

double Median(std::vector<double>* v) {
  if (v->empty()) return NAN;
  const auto mid = v->begin() + static_cast<std::ptrdiff_t>(v->size() / 2);
  std::nth_element(v->begin(), mid, v->end());
  return *mid;
}

// The pixel pitch (mm) on the surface in `r`: the points lie on the grid's
// rays, so x / z of two pixels of a row differ by their column distance over
// the focal length; times the median depth.
double PixelPitchMm(const DepthField& d, const cv::Rect& r) {
  std::vector<double> inv_f, z;
  for (int y = r.y; y < r.y + r.height; ++y) {
    const cv::Vec3f* p = d.points_mm.ptr<cv::Vec3f>(y);
    const uint8_t* v = d.valid.ptr<uint8_t>(y);
    int first = -1, last = -1;
    for (int x = r.x; x < r.x + r.width; ++x) {
      if (!v[x]) continue;
      if (first < 0) first = x;
      last = x;
      z.push_back(p[x][2]);
    }
    if (first >= 0 && last - first >= 8)
      inv_f.push_back((p[last][0] / p[last][2] - p[first][0] / p[first][2]) / (last - first));
  }
  return Median(&inv_f) * Median(&z);
}

}  // namespace

bool MouthInteriorOptions::IsValid(std::string* error) const {
  if (!(min_depth_behind_mm > 0)) {
    *error = "mouth interior: min_depth_behind_mm must be positive, got " + std::to_string(min_depth_behind_mm);
    return false;
  }
  if (!(min_piece_mm2 >= 0)) {
    *error = "mouth interior: min_piece_mm2 must be at least 0, got " + std::to_string(min_piece_mm2);
    return false;
  }
  if (!(dark_fraction >= 0 && dark_fraction < 1)) {
    *error = "mouth interior: dark_fraction must be in [0, 1), got " + std::to_string(dark_fraction);
    return false;
  }
  return true;
}

Status RemoveMouthInterior(const cv::Rect& mouth, const MouthInteriorOptions& options, DepthField* depth,
                           MouthInteriorResult* result) {
  std::string error;
  if (!options.IsValid(&error)) return Status::Error(error);
  if (depth == nullptr || result == nullptr) return Status::Error("mouth interior: null depth field or result");
  const cv::Size size = depth->points_mm.size();
  if (depth->valid.size() != size)
    return Status::Error("mouth interior: the depth field's valid mask and points differ in size");
  const bool has_texture = !depth->texture.empty();
  if (has_texture && depth->texture.size() != size)
    return Status::Error("mouth interior: the depth field's texture and points differ in size");
  result->removed = cv::Mat1b(size, uint8_t{0});
  result->removed_pixels = 0;
  const cv::Rect r = mouth & cv::Rect(0, 0, size.width, size.height);
  if (r.width < 3 || r.height < 3) return Status::Ok();

  // In each column, the frontmost valid pixel above a pixel (in the
  // rectangle) and the frontmost below it; a pixel behind both by more than
  // the parameter lies between the lips.
  // The fronts are taken from a 3x3 median of the valid depths, so that
  // one stray pixel in front (a mixed pixel at an edge) is no front.
  cv::Mat1f zm(r.size(), FLT_MAX);
  {
    float window[9];
    for (int y = 0; y < r.height; ++y)
      for (int x = 0; x < r.width; ++x) {
        if (!depth->valid(r.y + y, r.x + x)) continue;
        int k = 0;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int yy = r.y + y + dy, xx = r.x + x + dx;
            if (yy < r.y || yy >= r.y + r.height || xx < r.x || xx >= r.x + r.width || !depth->valid(yy, xx)) continue;
            window[k++] = depth->points_mm(yy, xx)[2];
          }
        std::nth_element(window, window + k / 2, window + k);
        zm(y, x) = window[k / 2];
      }
  }
  cv::Mat1b behind(r.size(), uint8_t{0});
  // Per column, the frontmost (smallest z) above and below each pixel; then
  // the frontmost over the columns within reach on either side.
  cv::Mat1f above(r.size()), below(r.size());
  for (int x = 0; x < r.width; ++x) {
    float front = FLT_MAX;
    for (int y = 0; y < r.height; ++y) {
      above(y, x) = front;
      front = std::min(front, zm(y, x));
    }
    front = FLT_MAX;
    for (int y = r.height - 1; y >= 0; --y) {
      below(y, x) = front;
      front = std::min(front, zm(y, x));
    }
  }
  // Behind both fronts of its own column: between the lips. Where one lip
  // lies in a projector shadow (no depth), the fronts of the columns within
  // reach on either side stand in, but only for pixels connected to the
  // former (a wider reach alone would also take the skin beside the mouth's
  // corners, where the face curves away from the lips).
  const auto behind_both = [&](const cv::Mat1f& a, const cv::Mat1f& b, cv::Mat1b* out) {
    *out = cv::Mat1b(r.size(), uint8_t{0});
    for (int y = 0; y < r.height; ++y)
      for (int x = 0; x < r.width; ++x) {
        if (!depth->valid(r.y + y, r.x + x) || a(y, x) == FLT_MAX || b(y, x) == FLT_MAX) continue;
        if (depth->points_mm(r.y + y, r.x + x)[2] - std::max(a(y, x), b(y, x)) > options.min_depth_behind_mm)
          (*out)(y, x) = 255;
      }
  };
  behind_both(above, below, &behind);
  const double pitch = PixelPitchMm(*depth, r);
  const bool scaled = std::isfinite(pitch) && pitch > 0;
  const int reach = scaled ? static_cast<int>(std::lround(options.front_reach_mm / pitch)) : 0;
  if (reach > 0) {
    // A neighbour column's front on one side, shifted by how far the two
    // columns' fronts on the other side differ (the face's slope across
    // the columns), stands in for a column's own.
    cv::Mat1f a2 = above.clone(), b2 = below.clone();
    for (int y = 0; y < r.height; ++y)
      for (int x = 0; x < r.width; ++x) {
        const float a = above(y, x), b = below(y, x);
        for (int dx = -reach; dx <= reach; ++dx) {
          const int xx = x + dx;
          if (dx == 0 || xx < 0 || xx >= r.width) continue;
          const float an = above(y, xx), bn = below(y, xx);
          if (an == FLT_MAX || bn == FLT_MAX) continue;
          // Only columns whose other front agrees within the parameter
          // are comparable: the same lip, not a lip and a shadow's edge.
          if (a != FLT_MAX && std::abs(a - an) < options.min_depth_behind_mm)
            b2(y, x) = std::min(b2(y, x), bn + (a - an));
          if (b != FLT_MAX && std::abs(b - bn) < options.min_depth_behind_mm)
            a2(y, x) = std::min(a2(y, x), an + (b - bn));
        }
      }
    // And a stand-in is needed on one side only: the pixel is behind its
    // own column's front on the other.
    cv::Mat1b wide;
    behind_both(a2, b2, &wide);
    for (int y = 0; y < r.height; ++y)
      for (int x = 0; x < r.width; ++x)
        if (wide(y, x) && !(depth->points_mm(r.y + y, r.x + x)[2] - std::min(above(y, x), below(y, x)) >
                             options.min_depth_behind_mm))
          wide(y, x) = 0;
    cv::Mat1i labels;
    const int m = cv::connectedComponents(wide, labels, 8, CV_32S);
    std::vector<uint8_t> seeded(static_cast<size_t>(m), 0);
    for (int y = 0; y < r.height; ++y)
      for (int x = 0; x < r.width; ++x)
        if (behind(y, x)) seeded[static_cast<size_t>(labels(y, x))] = 1;
    for (int y = 0; y < r.height; ++y)
      for (int x = 0; x < r.width; ++x)
        if (wide(y, x) && seeded[static_cast<size_t>(labels(y, x))]) behind(y, x) = 255;
  }

  // Pieces too small to be mouth stay.
  const double min_area_px = scaled ? options.min_piece_mm2 / (pitch * pitch) : 0;
  cv::Mat1i labels, stats;
  cv::Mat centroids;
  const int n = cv::connectedComponentsWithStats(behind, labels, stats, centroids, 8, CV_32S);
  for (int y = 0; y < r.height; ++y)
    for (int x = 0; x < r.width; ++x) {
      const int l = labels(y, x);
      if (l > 0 && stats(l, cv::CC_STAT_AREA) < min_area_px) behind(y, x) = 0;
    }

  // The cavity's dark pixels that touch the removal go with it.
  if (has_texture && options.dark_fraction > 0 && cv::countNonZero(behind) > 0) {
    std::vector<double> grey;
    for (int y = r.y; y < r.y + r.height; ++y)
      for (int x = r.x; x < r.x + r.width; ++x)
        if (depth->valid(y, x) && !behind(y - r.y, x - r.x)) grey.push_back(depth->texture(y, x));
    const double dark = options.dark_fraction * Median(&grey);
    cv::Mat1b candidate(r.size(), uint8_t{0});
    for (int y = 0; y < r.height; ++y)
      for (int x = 0; x < r.width; ++x)
        if (behind(y, x) || (depth->valid(r.y + y, r.x + x) && depth->texture(r.y + y, r.x + x) < dark))
          candidate(y, x) = 255;
    const int m = cv::connectedComponents(candidate, labels, 8, CV_32S);
    std::vector<uint8_t> touches(static_cast<size_t>(m), 0);
    for (int y = 0; y < r.height; ++y)
      for (int x = 0; x < r.width; ++x)
        if (behind(y, x)) touches[static_cast<size_t>(labels(y, x))] = 1;
    for (int y = 0; y < r.height; ++y)
      for (int x = 0; x < r.width; ++x)
        if (candidate(y, x) && touches[static_cast<size_t>(labels(y, x))]) behind(y, x) = 255;
  }
  (void)n;

  for (int y = 0; y < r.height; ++y)
    for (int x = 0; x < r.width; ++x) {
      if (!behind(y, x)) continue;
      depth->valid(r.y + y, r.x + x) = 0;
      depth->points_mm(r.y + y, r.x + x) = cv::Vec3f(NAN, NAN, NAN);
      result->removed(r.y + y, r.x + x) = 255;
      ++result->removed_pixels;
    }
  return Status::Ok();
}

}  // namespace articula::preprocess
