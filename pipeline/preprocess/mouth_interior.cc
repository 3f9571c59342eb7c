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

// The median z of the valid pixels of `r` within `half` pixels of (y, x),
// itself included (so there is at least one).
float MedianDepth(const DepthField& d, const cv::Rect& r, int y, int x, int half) {
  float window[25];
  int k = 0;
  for (int yy = std::max(r.y, y - half); yy <= std::min(r.y + r.height - 1, y + half); ++yy)
    for (int xx = std::max(r.x, x - half); xx <= std::min(r.x + r.width - 1, x + half); ++xx)
      if (d.valid(yy, xx)) window[k++] = d.points_mm(yy, xx)[2];
  std::nth_element(window, window + k / 2, window + k);
  return window[k / 2];
}

// MedianDepth(d, r, y, x, 1) where all nine pixels are in `r` and valid
// (nearly all of them): the same median by Devillard's 19-exchange network
// instead of nth_element, a fifth of the time.
bool MedianDepth3x3Full(const DepthField& d, const cv::Rect& r, int y, int x, float* median) {
  if (y - 1 < r.y || y + 1 >= r.y + r.height || x - 1 < r.x || x + 1 >= r.x + r.width) return false;
  float p[9];
  for (int j = 0; j < 3; ++j) {
    const uint8_t* v = d.valid.ptr<uint8_t>(y - 1 + j) + x - 1;
    if (!(v[0] && v[1] && v[2])) return false;
    const cv::Vec3f* q = d.points_mm.ptr<cv::Vec3f>(y - 1 + j) + x - 1;
    p[3 * j] = q[0][2], p[3 * j + 1] = q[1][2], p[3 * j + 2] = q[2][2];
  }
  const auto sort = [&](int a, int b) {
    const float lo = std::min(p[a], p[b]), hi = std::max(p[a], p[b]);
    p[a] = lo, p[b] = hi;
  };
  sort(1, 2), sort(4, 5), sort(7, 8), sort(0, 1), sort(3, 4), sort(6, 7), sort(1, 2), sort(4, 5), sort(7, 8);
  sort(0, 3), sort(5, 8), sort(4, 7), sort(3, 6), sort(1, 4), sort(2, 5), sort(4, 7), sort(4, 2), sort(6, 4);
  sort(4, 2);
  *median = p[4];
  return true;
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
  result->removed = cv::Mat1b(size, uint8_t{0});
  result->removed_pixels = 0;
  const cv::Rect r = mouth & cv::Rect(0, 0, size.width, size.height);
  if (r.width < 3 || r.height < 3) return Status::Ok();

  // The fronts are taken from a 3x3 median of the valid depths, so that a
  // stray pixel in front (misdecoded, or mixed at an edge) is no front.
  cv::Mat1f zm(r.size(), FLT_MAX);
  for (int y = 0; y < r.height; ++y)
    for (int x = 0; x < r.width; ++x)
      if (depth->valid(r.y + y, r.x + x) && !MedianDepth3x3Full(*depth, r, r.y + y, r.x + x, &zm(y, x)))
        zm(y, x) = MedianDepth(*depth, r, r.y + y, r.x + x, 1);
  // Per column, the frontmost (smallest z) above and below each pixel, and
  // the rows where they are.
  cv::Mat1f above(r.size()), below(r.size());
  cv::Mat1i above_row(r.size()), below_row(r.size());
  for (int x = 0; x < r.width; ++x) {
    float front = FLT_MAX;
    int row = -1;
    for (int y = 0; y < r.height; ++y) {
      above(y, x) = front;
      above_row(y, x) = row;
      if (zm(y, x) < front) front = zm(y, x), row = y;
    }
    front = FLT_MAX;
    row = -1;
    for (int y = r.height - 1; y >= 0; --y) {
      below(y, x) = front;
      below_row(y, x) = row;
      if (zm(y, x) < front) front = zm(y, x), row = y;
    }
  }
  const auto has_fronts = [&](int y, int x) {
    return depth->valid(r.y + y, r.x + x) && above(y, x) != FLT_MAX && below(y, x) != FLT_MAX;
  };
  const auto zat = [&](int y, int x) { return depth->points_mm(r.y + y, r.x + x)[2]; };

  // Seeds: behind both fronts, so between the lips whatever their depths.
  cv::Mat1b behind(r.size(), uint8_t{0});
  for (int y = 0; y < r.height; ++y)
    for (int x = 0; x < r.width; ++x)
      if (has_fronts(y, x) && zat(y, x) - std::max(above(y, x), below(y, x)) > options.min_depth_behind_mm)
        behind(y, x) = 255;
  // Pieces too small to be mouth are noise on the lips.
  const double pitch = PixelPitchMm(*depth, r);
  const double min_area_px = std::isfinite(pitch) && pitch > 0 ? options.min_piece_mm2 / (pitch * pitch) : 0;
  cv::Mat1i labels, stats;
  cv::Mat centroids;
  cv::connectedComponentsWithStats(behind, labels, stats, centroids, 8, CV_32S);
  for (int y = 0; y < r.height; ++y)
    for (int x = 0; x < r.width; ++x) {
      const int l = labels(y, x);
      if (l > 0 && stats(l, cv::CC_STAT_AREA) < min_area_px) behind(y, x) = 0;
    }
  // Grown into what lies behind the chord from the front above to the front
  // below: where one lip lies further back than the other (the lower lip
  // recedes as the jaw opens), the teeth next to the forward one are behind
  // it by the full step but behind the other by less. Only what is
  // connected to the seeds, and behind both fronts by half the parameter:
  // the chord also passes in front of the skin's valleys (below the lower
  // lip) and of the upper lip where the nose's base reaches into the
  // rectangle.
  if (cv::countNonZero(behind) > 0) {
    cv::Mat1b candidate = behind.clone();
    for (int y = 0; y < r.height; ++y)
      for (int x = 0; x < r.width; ++x) {
        if (!has_fronts(y, x)) continue;
        const int ya = above_row(y, x), yb = below_row(y, x);
        const float chord = above(y, x) + (below(y, x) - above(y, x)) * static_cast<float>(y - ya) / static_cast<float>(yb - ya);
        if (zat(y, x) - chord > options.min_depth_behind_mm &&
            zat(y, x) - std::max(above(y, x), below(y, x)) > 0.5 * options.min_depth_behind_mm)
          candidate(y, x) = 255;
      }
    const int m = cv::connectedComponents(candidate, labels, 8, CV_32S);
    std::vector<uint8_t> seeded(static_cast<size_t>(m), 0);
    for (int y = 0; y < r.height; ++y)
      for (int x = 0; x < r.width; ++x)
        if (behind(y, x)) seeded[static_cast<size_t>(labels(y, x))] = 1;
    for (int y = 0; y < r.height; ++y)
      for (int x = 0; x < r.width; ++x)
        if (candidate(y, x) && seeded[static_cast<size_t>(labels(y, x))]) behind(y, x) = 255;
  }

  // The pixels straddling the lips' inner edge (the camera's and the
  // projector's blur give them a depth between lip and tooth) go with the
  // interior when they touch it and lie behind both fronts by half the
  // parameter: neither lip nor tooth, they would put a step in the fill.
  // So do those touching it that lie off their neighbours' surface (the
  // 5x5 median) by more than the parameter: misdecoded, often by tens of mm,
  // they come two deep at the edge (a second pass).
  for (int pass = 0; pass < 2; ++pass) {
    cv::Mat1b ring;
    cv::dilate(behind, ring, cv::Mat(), cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
    for (int y = 0; y < r.height; ++y)
      for (int x = 0; x < r.width; ++x) {
        if (!ring(y, x) || behind(y, x) || !depth->valid(r.y + y, r.x + x)) continue;
        const float zz = depth->points_mm(r.y + y, r.x + x)[2];
        const bool straddles = pass == 0 && above(y, x) != FLT_MAX && below(y, x) != FLT_MAX &&
                               zz - std::max(above(y, x), below(y, x)) > 0.5 * options.min_depth_behind_mm;
        const bool stray = std::abs(zz - MedianDepth(*depth, r, r.y + y, r.x + x, 2)) > options.min_depth_behind_mm;
        if (straddles || stray) ring(y, x) = 128;
      }
    behind.setTo(255, ring == 128);
  }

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
