#include "pipeline/io/plot_picture.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace articula::io {

namespace {

const cv::Scalar kInk(40, 40, 40), kGrid(228, 228, 228);
const cv::Vec3b kPaper(255, 255, 255);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kTickScale = 0.42, kLabelScale = 0.5, kTitleScale = 0.62;
constexpr int kLeft = 80, kTop = 46, kBottom = 60, kRight = 22, kLegendRow = 22, kSwatch = 12;

// Step of about `raw` that is 1, 2 or 5 times a power of ten.
double NiceStep(double raw) {
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / p;
  return (f <= 1 ? 1 : f <= 2 ? 2 : f <= 5 ? 5 : 10) * p;
}

std::string Format(double v, double step) {
  const int decimals = std::clamp(static_cast<int>(-std::floor(std::log10(step) + 1e-9)), 0, 6);
  if (std::abs(v) < step * 1e-6) v = 0;  // no "-0"
  char s[32];
  std::snprintf(s, sizeof s, "%.*f", decimals, v);
  return s;
}

struct Tick {
  double at;
  std::string label;  // empty: a tick mark only
};

std::vector<Tick> NiceTicks(double lo, double hi, double* step_out = nullptr) {
  const double step = NiceStep((hi - lo) / 6);
  if (step_out) *step_out = step;
  std::vector<Tick> ticks;
  for (double k = std::ceil(lo / step - 1e-9); k * step <= hi + step * 1e-9; ++k)
    ticks.push_back({k * step, Format(k * step, step)});
  return ticks;
}

struct LegendEntry {
  std::string name;
  cv::Scalar colour;
};

int LegendWidth(const std::vector<LegendEntry>& legend) {
  int w = 0, base = 0;
  for (const LegendEntry& e : legend) w = std::max(w, cv::getTextSize(e.name, kFont, kTickScale, 1, &base).width);
  return legend.empty() ? 0 : w + kSwatch + 14;
}

cv::Rect PlotArea(cv::Size size, int legend_width, const char* chart) {
  if (size.width < 200 || size.height < 150)
    throw std::invalid_argument(std::string(chart) + ": size " + std::to_string(size.width) + "x" +
                                std::to_string(size.height) + ", expected at least 200x150");
  const int right = kRight + (legend_width > 0 ? legend_width + 16 : 0);
  // A legend wider than half the chart is cut at its edge rather than squeezing the plot away.
  const int width = std::max(size.width / 2, size.width - kLeft - right);
  return {kLeft, kTop, width, size.height - kTop - kBottom};
}

void PutText(cv::Mat3b& img, const std::string& text, cv::Point at, double scale, int align_x, int align_y) {
  // align: -1 left/top at `at`, 0 centred, 1 right/bottom.
  int base = 0;
  const cv::Size s = cv::getTextSize(text, kFont, scale, 1, &base);
  const int x = at.x - (align_x + 1) * s.width / 2, y = at.y + (1 - align_y) * s.height / 2;
  cv::putText(img, text, {x, y}, kFont, scale, kInk, 1, cv::LINE_AA);
}

void DrawGrid(cv::Mat3b& img, const PlotAxes& axes, const std::vector<Tick>& x_ticks, const std::vector<Tick>& y_ticks,
              bool x_grid) {
  const cv::Rect& a = axes.area;
  for (const Tick& t : y_ticks) {
    const int y = static_cast<int>(std::lround(axes.ToPixel(0, t.at).y));
    cv::line(img, {a.x, y}, {a.x + a.width, y}, kGrid, 1);
  }
  if (x_grid)
    for (const Tick& t : x_ticks) {
      const int x = static_cast<int>(std::lround(axes.ToPixel(t.at, 0).x));
      cv::line(img, {x, a.y}, {x, a.y + a.height}, kGrid, 1);
    }
}

// Frame, ticks and their labels, axis labels (y turned to read upward), title and legend, over the data.
void DrawFrame(cv::Mat3b& img, const PlotAxes& axes, const std::vector<Tick>& x_ticks, const std::vector<Tick>& y_ticks,
               const std::string& title, const std::string& x_label, const std::string& y_label,
               const std::vector<LegendEntry>& legend, bool round_swatches) {
  const cv::Rect& a = axes.area;
  const int bottom = a.y + a.height;
  for (const Tick& t : x_ticks) {
    const int x = static_cast<int>(std::lround(axes.ToPixel(t.at, 0).x));
    cv::line(img, {x, bottom}, {x, bottom + (t.label.empty() ? 3 : 6)}, kInk, 1);
    if (!t.label.empty()) PutText(img, t.label, {x, bottom + 10}, kTickScale, 0, -1);
  }
  for (const Tick& t : y_ticks) {
    const int y = static_cast<int>(std::lround(axes.ToPixel(0, t.at).y));
    cv::line(img, {a.x - 6, y}, {a.x, y}, kInk, 1);
    PutText(img, t.label, {a.x - 9, y}, kTickScale, 1, 0);
  }
  cv::rectangle(img, {a.x, a.y}, {a.x + a.width, bottom}, kInk, 1);
  if (!x_label.empty()) PutText(img, x_label, {a.x + a.width / 2, img.rows - 12}, kLabelScale, 0, 1);
  if (!title.empty()) PutText(img, title, {img.cols / 2, kTop / 2}, kTitleScale, 0, 0);
  if (!y_label.empty()) {
    int base = 0;
    const cv::Size s = cv::getTextSize(y_label, kFont, kLabelScale, 1, &base);
    cv::Mat3b strip(s.height + base + 4, s.width + 4, kPaper);
    cv::putText(strip, y_label, {2, s.height + 2}, kFont, kLabelScale, kInk, 1, cv::LINE_AA);
    cv::Mat3b turned;
    cv::rotate(strip, turned, cv::ROTATE_90_COUNTERCLOCKWISE);
    const int top = std::max(0, a.y + a.height / 2 - turned.rows / 2);
    const cv::Rect to(6, top, turned.cols, std::min(turned.rows, img.rows - top));
    turned(cv::Rect(0, 0, to.width, to.height)).copyTo(img(to));
  }
  const int lx = a.x + a.width + 16;
  for (size_t i = 0; i < legend.size(); ++i) {
    const int cy = a.y + 10 + static_cast<int>(i) * kLegendRow;
    if (round_swatches)
      cv::circle(img, {lx + kSwatch / 2, cy}, kSwatch / 2 - 1, legend[i].colour, cv::FILLED, cv::LINE_AA);
    else
      cv::rectangle(img, {lx, cy - kSwatch / 2}, {lx + kSwatch - 1, cy + kSwatch / 2 - 1}, legend[i].colour,
                    cv::FILLED);
    PutText(img, legend[i].name, {lx + kSwatch + 6, cy}, kTickScale, -1, 0);
  }
}

}  // namespace

cv::Point2d PlotAxes::ToPixel(double x, double y) const {
  return {area.x + (x - x_min) / (x_max - x_min) * area.width,
          area.y + area.height - (y - y_min) / (y_max - y_min) * area.height};
}

cv::Mat3b BarChart(const std::vector<Series>& series, const std::string& title, const std::string& x_label,
                   const std::string& y_label, cv::Size size, PlotAxes* axes_out) {
  std::vector<LegendEntry> legend;
  if (std::any_of(series.begin(), series.end(), [](const Series& s) { return !s.name.empty(); }))
    for (const Series& s : series) legend.push_back({s.name, s.colour});
  PlotAxes axes;
  axes.area = PlotArea(size, LegendWidth(legend), "BarChart");

  size_t n = 0;
  double lo = 0, hi = 0;
  for (const Series& s : series) {
    n = std::max(n, s.values.size());
    for (double v : s.values)
      if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  }
  if (!(hi > lo)) hi = 1;
  // Round ends with a little headroom: the tallest bar does not touch the frame.
  double step = 0;
  NiceTicks(lo, hi, &step);
  const double room = 0.04 * (hi - lo);
  axes.y_min = lo < 0 ? std::floor((lo - room) / step - 1e-9) * step : 0;
  axes.y_max = hi > 0 ? std::ceil((hi + room) / step - 1e-9) * step : 0;
  axes.x_min = 0.5;
  axes.x_max = std::max<double>(1, static_cast<double>(n)) + 0.5;
  const std::vector<Tick> y_ticks = NiceTicks(axes.y_min, axes.y_max);

  // Categories 1..n; labels every k-th when all would collide.
  int base = 0;
  const int label_px = cv::getTextSize(std::to_string(n), kFont, kTickScale, 1, &base).width + 10;
  const double category_px = axes.area.width / (axes.x_max - axes.x_min);
  int every = 1;
  while (every * category_px < label_px) every = every == 1 ? 2 : every == 2 ? 5 : every * 2;
  std::vector<Tick> x_ticks;
  for (size_t i = 1; i <= n; ++i) x_ticks.push_back({static_cast<double>(i), i % every == 0 ? std::to_string(i) : ""});

  cv::Mat3b img(size, kPaper);
  DrawGrid(img, axes, x_ticks, y_ticks, false);
  // A group takes 80% of its category; its bars share that equally.
  const double bar = 0.8 / std::max<size_t>(1, series.size());
  const int base_row = static_cast<int>(std::lround(axes.ToPixel(0, 0).y));
  for (size_t s = 0; s < series.size(); ++s)
    for (size_t i = 0; i < series[s].values.size(); ++i) {
      const double v = series[s].values[i];
      if (!std::isfinite(v)) continue;
      const double left = static_cast<double>(i + 1) - 0.4 + static_cast<double>(s) * bar;
      const int x0 = static_cast<int>(std::lround(axes.ToPixel(left, 0).x));
      const int x1 = std::max(x0 + 1, static_cast<int>(std::lround(axes.ToPixel(left + bar, 0).x)));
      const int top = static_cast<int>(std::lround(axes.ToPixel(0, v).y));
      if (top == base_row) continue;
      // Rows [top, base) for a positive value, [base + 1, top] for a negative one: |top - base| rows.
      const cv::Rect r = top < base_row ? cv::Rect(x0, top, x1 - x0, base_row - top)
                                        : cv::Rect(x0, base_row + 1, x1 - x0, top - base_row);
      cv::rectangle(img, r, series[s].colour, cv::FILLED);
    }
  if (axes.y_min < 0) cv::line(img, {axes.area.x, base_row}, {axes.area.x + axes.area.width, base_row}, kInk, 1);
  DrawFrame(img, axes, x_ticks, y_ticks, title, x_label, y_label, legend, false);
  if (axes_out) *axes_out = axes;
  return img;
}

cv::Scalar ClassColour(int cls) {
  // Tableau's ten, then their light companions (BGR).
  static const cv::Scalar kPalette[] = {
      {180, 119, 31},  {14, 127, 255},  {44, 160, 44},   {40, 39, 214},   {189, 103, 148},
      {75, 86, 140},   {194, 119, 227}, {127, 127, 127}, {34, 189, 188},  {207, 190, 23},
      {232, 199, 174}, {120, 187, 255}, {138, 223, 152}, {150, 152, 255}, {213, 176, 197},
      {148, 156, 196}, {210, 182, 247}, {199, 199, 199}, {141, 219, 219}, {229, 218, 158}};
  constexpr int kCount = static_cast<int>(std::size(kPalette));
  if (cls < 0) return {160, 160, 160};
  return kPalette[cls % kCount];
}

cv::Mat3b ScatterPlot(const std::vector<ScatterPoint>& points, const std::vector<std::string>& class_names,
                      const std::string& title, const std::string& x_label, const std::string& y_label,
                      cv::Size size, PlotAxes* axes_out) {
  std::vector<LegendEntry> legend;
  for (size_t c = 0; c < class_names.size(); ++c) legend.push_back({class_names[c], ClassColour(static_cast<int>(c))});
  PlotAxes axes;
  axes.area = PlotArea(size, LegendWidth(legend), "ScatterPlot");

  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  for (const ScatterPoint& p : points) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) continue;
    x0 = std::min(x0, p.x), x1 = std::max(x1, p.x), y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
  }
  auto range = [](double lo, double hi, double* min, double* max) {
    if (!(hi >= lo)) lo = 0, hi = 1;  // no finite point
    if (hi == lo) {                   // one value: a range around it
      const double d = std::max(1.0, std::abs(lo) * 0.1);
      lo -= d, hi += d;
    }
    const double pad = 0.05 * (hi - lo);
    *min = lo - pad, *max = hi + pad;
  };
  range(x0, x1, &axes.x_min, &axes.x_max);
  range(y0, y1, &axes.y_min, &axes.y_max);
  const std::vector<Tick> x_ticks = NiceTicks(axes.x_min, axes.x_max), y_ticks = NiceTicks(axes.y_min, axes.y_max);

  cv::Mat3b img(size, kPaper);
  DrawGrid(img, axes, x_ticks, y_ticks, true);
  constexpr int kShift = 4;  // sub-pixel centres
  for (const ScatterPoint& p : points) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) continue;
    const cv::Point2d at = axes.ToPixel(p.x, p.y);
    const cv::Point centre(static_cast<int>(std::lround(at.x * (1 << kShift))),
                           static_cast<int>(std::lround(at.y * (1 << kShift))));
    cv::circle(img, centre, 4 << kShift, ClassColour(p.cls), cv::FILLED, cv::LINE_AA, kShift);
  }
  DrawFrame(img, axes, x_ticks, y_ticks, title, x_label, y_label, legend, true);
  if (axes_out) *axes_out = axes;
  return img;
}

}  // namespace articula::io
