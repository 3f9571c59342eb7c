#include "pipeline/model/mouth_weights.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace articula::model {

bool MouthWeightOptions::IsValid(std::string* error) const {
  if (!(margin_mm >= 0) || !(falloff_mm > 0) || !(floor > 0 && floor <= 1)) {
    *error = "mouth weights: margin_mm >= 0, falloff_mm > 0 and 0 < floor <= 1 expected";
    return false;
  }
  return true;
}

Expected<std::vector<float>> MouthWeights(const std::vector<Eigen::Vector3f>& vertices,
                                          const std::vector<Eigen::Vector3d>& mouth_markers,
                                          const MouthWeightOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) return Status::Error(error);
  if (mouth_markers.size() < 3)
    return Status::Error("mouth weights: the reference has " + std::to_string(mouth_markers.size()) +
                         " markers around the mouth, 3 or more expected (or give --weights none|FILE)");
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  for (const auto& m : mouth_markers) centre += m.head<2>();
  centre /= static_cast<double>(mouth_markers.size());
  double ax = 0, ay = 0;
  for (const auto& m : mouth_markers) {
    ax = std::max(ax, std::abs(m.x() - centre.x()));
    ay = std::max(ay, std::abs(m.y() - centre.y()));
  }
  ax += options.margin_mm;
  ay += options.margin_mm;
  std::vector<float> w(vertices.size());
  const double s2 = 2 * options.falloff_mm * options.falloff_mm;
  for (size_t i = 0; i < vertices.size(); ++i) {
    const double dx = (vertices[i].x() - centre.x()) / ax, dy = (vertices[i].y() - centre.y()) / ay;
    const double r = std::sqrt(dx * dx + dy * dy);
    // Distance outside the ellipse along the ray from its centre, in mm.
    const double d = r <= 1 ? 0.0 : (r - 1) / r * std::hypot(vertices[i].x() - centre.x(), vertices[i].y() - centre.y());
    w[i] = static_cast<float>(options.floor + (1 - options.floor) * std::exp(-d * d / s2));
  }
  return w;
}

Expected<std::vector<float>> ReadVertexWeights(const std::string& path, size_t reference_vertices) {
  std::ifstream in(path);
  if (!in) return Status::Error(path + ": cannot open the weight file");
  std::vector<float> w;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream fields(line);
    std::string field;
    while (fields >> field) {
      char* end = nullptr;
      const double v = std::strtod(field.c_str(), &end);
      if (end == field.c_str() || *end != '\0' || !std::isfinite(v) || v <= 0)
        return Status::Error(path + " line " + std::to_string(n) + ": '" + field + "' is not a positive number");
      w.push_back(static_cast<float>(v));
    }
  }
  if (w.size() != reference_vertices)
    return Status::Error(path + ": " + std::to_string(w.size()) + " weights, expected one per reference vertex (" +
                         std::to_string(reference_vertices) + ")");
  return w;
}

}  // namespace articula::model
