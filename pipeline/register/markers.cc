#include "pipeline/register/markers.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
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
  if (!(max_sqdiff_to_variance >= 0) || !(max_invalid_fraction >= 0 && max_invalid_fraction <= 1)) {
    *error = "marker tracking: expected max_sqdiff_to_variance >= 0 and max_invalid_fraction in [0, 1] (got " +
             std::to_string(max_sqdiff_to_variance) + ", " + std::to_string(max_invalid_fraction) + ")";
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

namespace {

// One marker: the template of `source` around `p` searched for in `next`
// around `centre` (a window of search_px), compared where `source_mask`
// (optional) is non-zero. Lost (found false) as MarkerTrackOptions says.
TrackedMarker MatchOne(const cv::Mat1b& source, const cv::Point2d& p, const cv::Mat1b& next, const cv::Point2d& centre,
                       const MarkerTrackOptions& options, const cv::Mat1b* next_valid, const cv::Mat1b* source_mask,
                       cv::Mat1f* score) {
  TrackedMarker out;
  const int t = options.template_px, s = options.search_px;
  // The template's top-left, whole pixels; the marker sits at p - tl in it.
  const cv::Point tl(static_cast<int>(std::lround(p.x - 0.5 * t)), static_cast<int>(std::lround(p.y - 0.5 * t)));
  const cv::Point shift(static_cast<int>(std::lround(centre.x - p.x)), static_cast<int>(std::lround(centre.y - p.y)));
  const cv::Rect tr(tl.x, tl.y, t, t);
  const cv::Rect sr(tl.x + shift.x - (s - t) / 2, tl.y + shift.y - (s - t) / 2, s, s);
  if ((tr & cv::Rect(0, 0, source.cols, source.rows)) != tr || (sr & cv::Rect(0, 0, next.cols, next.rows)) != sr)
    return out;  // too near the edge: lost
  // The template's pixels compared: all, or those in the mask.
  cv::Mat1b mask(t, t, uint8_t{1});
  if (source_mask && source_mask->size() == source.size()) mask = (*source_mask)(tr) != 0;
  const int compared = cv::countNonZero(mask);
  if (compared == 0) return out;
  // cv::matchTemplate(next(sr), source(tr), *score, cv::TM_SQDIFF, mask),
  // by hand: at this size (11x11 offsets of a 10x10 template) OpenCV's
  // general path (correlation plus integral sums, in float) costs several
  // times the direct sum, which is also exact (integers, under 2^24 up to
  // 16x16).
  if (t > 16) {
    cv::matchTemplate(next(sr), source(tr), *score, cv::TM_SQDIFF, mask);
  } else {
    score->create(s - t + 1, s - t + 1);
    for (int oy = 0; oy < score->rows; ++oy)
      for (int ox = 0; ox < score->cols; ++ox) {
        int sum = 0;
        for (int j = 0; j < t; ++j) {
          const uint8_t* a = next.ptr<uint8_t>(sr.y + oy + j) + sr.x + ox;
          const uint8_t* b = source.ptr<uint8_t>(tr.y + j) + tr.x;
          const uint8_t* m = mask[j];
          for (int i = 0; i < t; ++i) {
            const int d = static_cast<int>(a[i]) - static_cast<int>(b[i]);
            sum += m[i] ? d * d : 0;
          }
        }
        (*score)(oy, ox) = static_cast<float>(sum);
      }
  }
  double min_value = 0;
  cv::Point at;
  cv::minMaxLoc(*score, &min_value, nullptr, &at, nullptr);
  // On the window's edge the true minimum may lie beyond it.
  if (at.x == 0 || at.y == 0 || at.x == score->cols - 1 || at.y == score->rows - 1) return out;
  const double mean = min_value / compared;
  out.mean_sqdiff = mean;
  if (mean > options.max_mean_sqdiff) return out;
  if (options.max_sqdiff_to_variance > 0) {
    // Matching the template against plain skin costs about its own
    // variance; a true match a fraction of it.
    cv::Scalar mean_grey, deviation;
    cv::meanStdDev(source(tr), mean_grey, deviation, mask);
    if (mean > options.max_sqdiff_to_variance * deviation[0] * deviation[0]) return out;
  }
  // An exact match (no difference) is the minimum itself: no shift by a
  // fraction of a pixel matches better than none.
  const cv::Mat1f& sc = *score;
  const bool exact = min_value == 0;
  const double dx = exact ? 0 : Vertex(sc(at.y, at.x - 1), sc(at.y, at.x), sc(at.y, at.x + 1));
  const double dy = exact ? 0 : Vertex(sc(at.y - 1, at.x), sc(at.y, at.x), sc(at.y + 1, at.x));
  out.pixel = cv::Point2d(sr.x + at.x + dx + (p.x - tl.x), sr.y + at.y + dy + (p.y - tl.y));
  if (next_valid && next_valid->size() == next.size()) {
    const cv::Rect window(sr.x + at.x, sr.y + at.y, t, t);
    const int invalid = t * t - cv::countNonZero((*next_valid)(window));
    if (invalid > options.max_invalid_fraction * t * t) return out;
  }
  out.found = true;
  return out;
}

}  // namespace

std::vector<TrackedMarker> TrackMarkers(const cv::Mat1b& previous, const std::vector<TrackedMarker>& markers,
                                        const cv::Mat1b& next, const MarkerTrackOptions& options,
                                        const cv::Mat1b* next_valid) {
  std::vector<TrackedMarker> out(markers.size());
  std::string error;
  if (!options.IsValid(&error) || previous.size() != next.size()) return out;  // all lost
  cv::Mat1f score;
  for (size_t i = 0; i < markers.size(); ++i)
    if (markers[i].found)
      out[i] = MatchOne(previous, markers[i].pixel, next, markers[i].pixel, options, next_valid, nullptr, &score);
  return out;
}

std::vector<TrackedMarker> TrackMarkersFrom(const cv::Mat1b& source, const std::vector<cv::Point2d>& source_pixels,
                                            const cv::Mat1b& next, const std::vector<cv::Point2d>& predicted,
                                            const MarkerTrackOptions& options, const cv::Mat1b* next_valid,
                                            const cv::Mat1b* source_mask) {
  std::vector<TrackedMarker> out(source_pixels.size());
  std::string error;
  if (!options.IsValid(&error) || predicted.size() != source_pixels.size()) return out;  // all lost
  cv::Mat1f score;
  for (size_t i = 0; i < source_pixels.size(); ++i)
    if (std::isfinite(predicted[i].x) && std::isfinite(predicted[i].y))
      out[i] = MatchOne(source, source_pixels[i], next, predicted[i], options, next_valid, source_mask, &score);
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

namespace articula::reg {

bool MarkerPointFitted(const DepthField& depth, const cv::Point2d& pixel, int radius, Eigen::Vector3d* point) {
  Eigen::Vector3d near;
  if (!MarkerPoint(depth, pixel, &near)) return false;
  const int cx = static_cast<int>(std::lround(pixel.x)), cy = static_cast<int>(std::lround(pixel.y));
  // Least squares p(u, v) = a + b u + c v per coordinate, (u, v) the offset
  // from the marker's pixel, over the window's valid pixels.
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d atb = Eigen::Matrix3d::Zero();
  int used = 0;
  for (int y = cy - radius; y <= cy + radius; ++y)
    for (int x = cx - radius; x <= cx + radius; ++x) {
      if (x < 0 || y < 0 || x >= depth.width() || y >= depth.height() || !depth.valid(y, x)) continue;
      const cv::Vec3f q = depth.points_mm(y, x);
      // A pixel off the marker's surface (an edge behind it) is not used.
      if (std::abs(q[2] - near.z()) > 3.0) continue;
      const Eigen::Vector3d row(1, x - pixel.x, y - pixel.y);
      ata += row * row.transpose();
      atb += row * Eigen::RowVector3d(q[0], q[1], q[2]);
      ++used;
    }
  const int side = 2 * radius + 1;
  if (used * 10 < side * side * 6) {  // under 60% of the window: the near estimate
    *point = near;
    return true;
  }
  const Eigen::Matrix3d coef = ata.ldlt().solve(atb);  // rows: a, b, c; columns: x, y, z
  *point = coef.row(0).transpose();
  return true;
}

}  // namespace articula::reg
