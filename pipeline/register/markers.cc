#include "pipeline/register/markers.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace articula::reg {

bool MarkerDetectOptions::IsValid(std::string* error) const {
  if (!(min_contrast > 0) || tophat_px < 3 || min_area_px < 1 || max_area_px < min_area_px || !(min_fill > 0) ||
      min_fill > 1) {
    *error = "marker detection: expected min_contrast > 0, tophat_px >= 3, 1 <= min_area_px <= max_area_px, "
             "min_fill in (0, 1]";
    return false;
  }
  return true;
}

bool MarkerTrackOptions::IsValid(std::string* error) const {
  if (template_px < 4 || search_px < template_px + 2 || !(max_mean_sqdiff > 0)) {
    *error = "marker tracking: expected template_px >= 4, search_px >= template_px + 2, max_mean_sqdiff > 0 (got " +
             std::to_string(template_px) + ", " + std::to_string(search_px) + ", " + std::to_string(max_mean_sqdiff) +
             ")";
    return false;
  }
  return true;
}

Expected<std::vector<Marker2D>> DetectMarkers(const DepthField& depth, const MarkerDetectOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) return Status::Error(error);
  if (depth.texture.empty() || depth.texture.size() != depth.valid.size())
    return Status::Error("marker detection: the depth field has no texture of its size");
  // Bright small blobs: the white top-hat keeps what is brighter than its
  // surroundings over a window wider than a marker.
  cv::Mat1b tophat;
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(options.tophat_px, options.tophat_px));
  cv::morphologyEx(depth.texture, tophat, cv::MORPH_TOPHAT, kernel);
  cv::Mat1b bright = tophat >= options.min_contrast;
  bright &= depth.valid;
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(bright, labels, stats, centroids, 8, CV_32S);
  std::vector<double> sum_w(static_cast<size_t>(n), 0), sum_x(static_cast<size_t>(n), 0),
      sum_y(static_cast<size_t>(n), 0), peak(static_cast<size_t>(n), 0);
  for (int y = 0; y < labels.rows; ++y) {
    const int* l = labels.ptr<int>(y);
    const uint8_t* t = tophat.ptr<uint8_t>(y);
    for (int x = 0; x < labels.cols; ++x) {
      if (l[x] == 0) continue;
      const double w = t[x];
      sum_w[static_cast<size_t>(l[x])] += w;
      sum_x[static_cast<size_t>(l[x])] += w * x;
      sum_y[static_cast<size_t>(l[x])] += w * y;
      peak[static_cast<size_t>(l[x])] = std::max(peak[static_cast<size_t>(l[x])], w);
    }
  }
  std::vector<Marker2D> out;
  for (int i = 1; i < n; ++i) {
    const int area = stats.at<int>(i, cv::CC_STAT_AREA);
    const int bw = stats.at<int>(i, cv::CC_STAT_WIDTH), bh = stats.at<int>(i, cv::CC_STAT_HEIGHT);
    if (area < options.min_area_px || area > options.max_area_px) continue;
    if (static_cast<double>(area) / (bw * bh) < options.min_fill) continue;
    // A blob on the edge of the valid surface may be cut by a shadow: its
    // centre would be biased. Blobs with most of their border on invalid
    // surface are dropped here, the cut ones among the others below, by
    // their area (markers are all one size).
    const int x0 = stats.at<int>(i, cv::CC_STAT_LEFT), y0 = stats.at<int>(i, cv::CC_STAT_TOP);
    if (x0 == 0 || y0 == 0 || x0 + bw >= depth.valid.cols || y0 + bh >= depth.valid.rows) continue;
    int border = 0, invalid = 0;
    for (int y = y0 - 1; y <= y0 + bh; ++y)
      for (int x = x0 - 1; x <= x0 + bw; ++x) {
        if (y != y0 - 1 && y != y0 + bh && x != x0 - 1 && x != x0 + bw) continue;
        ++border;
        invalid += depth.valid(y, x) ? 0 : 1;
      }
    if (invalid * 2 > border) continue;
    Marker2D m;
    m.pixel = cv::Point2d(sum_x[static_cast<size_t>(i)] / sum_w[static_cast<size_t>(i)],
                          sum_y[static_cast<size_t>(i)] / sum_w[static_cast<size_t>(i)]);
    m.contrast = peak[static_cast<size_t>(i)];
    m.area = area;
    out.push_back(m);
  }
  // Painted markers are one size, foreshortened by less than half on a
  // face: a blob much smaller than the median is a marker cut by a shadow
  // or a fleck, not a whole marker.
  if (!out.empty()) {
    std::vector<int> areas;
    for (const auto& m : out) areas.push_back(m.area);
    std::nth_element(areas.begin(), areas.begin() + static_cast<std::ptrdiff_t>(areas.size() / 2), areas.end());
    const double median = areas[areas.size() / 2];
    out.erase(std::remove_if(out.begin(), out.end(), [&](const Marker2D& m) { return m.area < 0.6 * median; }),
              out.end());
  }
  std::sort(out.begin(), out.end(), [](const Marker2D& a, const Marker2D& b) { return a.contrast > b.contrast; });
  return out;
}

namespace {

// The offset of a parabola's vertex through (-1, a), (0, b), (1, c), in
// (-0.5, 0.5); 0 when flat.
double Vertex(double a, double b, double c) {
  const double d = a - 2 * b + c;
  if (!(d > 0)) return 0;
  return std::clamp(0.5 * (a - c) / d, -0.5, 0.5);
}

}  // namespace

std::vector<TrackedMarker> TrackMarkers(const cv::Mat1b& previous, const std::vector<TrackedMarker>& markers,
                                        const cv::Mat1b& next, const MarkerTrackOptions& options,
                                        const cv::Mat1b* next_valid) {
  std::vector<TrackedMarker> out(markers.size());
  std::string error;
  if (!options.IsValid(&error) || previous.size() != next.size()) return out;  // all lost
  const int t = options.template_px, s = options.search_px;
  const cv::Rect image(0, 0, next.cols, next.rows);
  cv::Mat1f score;
  for (size_t i = 0; i < markers.size(); ++i) {
    if (!markers[i].found) continue;
    const cv::Point2d p = markers[i].pixel;
    // The template's top-left, whole pixels; the marker sits at p - tl in it.
    const cv::Point tl(static_cast<int>(std::lround(p.x - 0.5 * t)), static_cast<int>(std::lround(p.y - 0.5 * t)));
    const cv::Rect tr(tl.x, tl.y, t, t);
    const cv::Rect sr(tl.x - (s - t) / 2, tl.y - (s - t) / 2, s, s);
    if ((tr & image) != tr || (sr & image) != sr) continue;  // too near the edge: lost
    cv::matchTemplate(next(sr), previous(tr), score, cv::TM_SQDIFF);
    double min_value = 0;
    cv::Point at;
    cv::minMaxLoc(score, &min_value, nullptr, &at, nullptr);
    // On the window's edge the true minimum may lie beyond it.
    if (at.x == 0 || at.y == 0 || at.x == score.cols - 1 || at.y == score.rows - 1) continue;
    const double mean = min_value / (t * t);
    out[i].mean_sqdiff = mean;
    if (mean > options.max_mean_sqdiff) continue;
    const double dx = Vertex(score(at.y, at.x - 1), score(at.y, at.x), score(at.y, at.x + 1));
    const double dy = Vertex(score(at.y - 1, at.x), score(at.y, at.x), score(at.y + 1, at.x));
    out[i].pixel = cv::Point2d(sr.x + at.x + dx + (p.x - tl.x), sr.y + at.y + dy + (p.y - tl.y));
    if (next_valid && next_valid->size() == next.size()) {
      const cv::Rect window(sr.x + at.x, sr.y + at.y, t, t);
      const int invalid = t * t - cv::countNonZero((*next_valid)(window));
      if (invalid * 10 > t * t) continue;
    }
    out[i].found = true;
  }
  return out;
}

bool MarkerPoint(const DepthField& depth, const cv::Point2d& pixel, Eigen::Vector3d* point) {
  const int x0 = static_cast<int>(std::floor(pixel.x)), y0 = static_cast<int>(std::floor(pixel.y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= depth.width() || y0 + 1 >= depth.height()) return false;
  const double ax = pixel.x - x0, ay = pixel.y - y0;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 2; ++i) {
      if (!depth.valid(y0 + j, x0 + i)) return false;
      const cv::Vec3f q = depth.points_mm(y0 + j, x0 + i);
      sum += (i ? ax : 1 - ax) * (j ? ay : 1 - ay) * Eigen::Vector3d(q[0], q[1], q[2]);
    }
  *point = sum;
  return true;
}

}  // namespace articula::reg
