// Simple charts for figures (the offline trainer's --pictures): a grouped bar
// chart and a scatter plot coloured by class, each with axes, ticks, tick
// labels, axis labels, a title and a legend, black on white.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace articula::io {

struct Series {
  std::string name;            // in the legend; a chart whose series are all unnamed has no legend
  std::vector<double> values;  // non-finite values are not drawn
  cv::Scalar colour;           // BGR
};

// Where a chart put its data, for annotating it afterwards (the charts fill it in when given `axes`):
// the data range [x_min, x_max] x [y_min, y_max] spans the plot area, y up.
struct PlotAxes {
  cv::Rect area;  // px: x_min at area.x, x_max at area.x + area.width, y_min at the bottom, area.y + area.height
  double x_min = 0, x_max = 1, y_min = 0, y_max = 1;

  cv::Point2d ToPixel(double x, double y) const;
};

// Grouped bar chart: bar i of each series side by side around x = i + 1 (e.g. explained variance per
// component, weighted and plain), from 0 to the value; the y axis runs from a round number at or below
// min(0, values) to one at or above max(0, values). Throws std::invalid_argument for a size below 200x150.
cv::Mat3b BarChart(const std::vector<Series>& series, const std::string& title, const std::string& x_label,
                   const std::string& y_label, cv::Size size = {900, 500}, PlotAxes* axes = nullptr);

struct ScatterPoint {
  double x, y;
  int cls;  // index into the class names and the palette; negative: unclassified, grey
};

// The colour of class `cls` in a scatter plot (BGR): a fixed palette of 20 distinct colours, cycling;
// grey for a negative class.
cv::Scalar ClassColour(int cls);

// Points as dots of their class's colour over the finite points' range (5% padding each side), legend
// of the class names right of the plot. Non-finite points are not drawn. Throws std::invalid_argument
// for a size below 200x150.
cv::Mat3b ScatterPlot(const std::vector<ScatterPoint>& points, const std::vector<std::string>& class_names,
                      const std::string& title, const std::string& x_label, const std::string& y_label,
                      cv::Size size = {800, 700}, PlotAxes* axes = nullptr);

}  // namespace articula::io
