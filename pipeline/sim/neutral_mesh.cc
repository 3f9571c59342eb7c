#include "pipeline/sim/neutral_mesh.h"

#include <cmath>
#include <random>

#include <opencv2/imgproc.hpp>

namespace articula::sim {

bool NeutralMeshOptions::IsValid(std::string* error) const {
  if (!(spacing_mm >= 0.5 && spacing_mm <= 10) || !(jitter >= 0 && jitter < 0.5) || !(margin > 0.3 && margin <= 0.97)) {
    *error = "neutral mesh: spacing in [0.5, 10] mm, jitter in [0, 0.5) and margin in (0.3, 0.97] expected";
    return false;
  }
  return true;
}

Expected<NeutralMesh> MakeNeutralMesh(const HeadModel& head, const NeutralMeshOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) return Status::Error(error);
  const double hw = head.half_width(), hh = head.half_height();
  const HeadPose neutral;
  // Kept: on the face's ellipse within the margin, and not in an eye opening.
  const auto keep = [&](const cv::Vec2d& m) {
    const double r2 = (m[0] / hw) * (m[0] / hw) + (m[1] / hh) * (m[1] / hh);
    if (r2 > options.margin) return false;
    const SurfacePoint p = head.At(m[0], m[1], neutral);
    return p.hit && (p.material == Material::kSkin || p.material == Material::kLip || p.material == Material::kMarker);
  };
  std::mt19937 rng(options.seed);
  std::uniform_real_distribution<double> u(-options.jitter, options.jitter);
  NeutralMesh out;
  cv::Subdiv2D subdiv(cv::Rect(static_cast<int>(-hw) - 2, static_cast<int>(-hh) - 2, static_cast<int>(2 * hw) + 4,
                               static_cast<int>(2 * hh) + 4));
  std::vector<int> vertex_of;  // Subdiv2D's vertex id -> ours
  const double s = options.spacing_mm;
  for (double y = -hh; y <= hh; y += s)
    for (double x = -hw; x <= hw; x += s) {
      const cv::Vec2d m(x + u(rng) * s, y + u(rng) * s);
      if (!keep(m)) continue;
      const int id = subdiv.insert(cv::Point2f(static_cast<float>(m[0]), static_cast<float>(m[1])));
      if (id >= static_cast<int>(vertex_of.size())) vertex_of.resize(static_cast<size_t>(id) + 1, -1);
      if (vertex_of[static_cast<size_t>(id)] >= 0) continue;  // a duplicate point
      vertex_of[static_cast<size_t>(id)] = static_cast<int>(out.material.size());
      out.material.push_back(m);
      const cv::Vec3d p = head.SkinToHead(m, neutral);
      out.mesh.vertices_mm.emplace_back(static_cast<float>(p[0]), static_cast<float>(p[1]), static_cast<float>(p[2]));
      out.mesh.grey.push_back(static_cast<uint8_t>(std::lround(255 * head.At(m[0], m[1], neutral).albedo)));
    }
  if (out.material.size() < 3) return Status::Error("neutral mesh: fewer than three samples on the face");
  // Delaunay triangles whose edges are all short and whose centre is on the face.
  std::vector<cv::Vec6f> triangles;
  subdiv.getTriangleList(triangles);
  const double longest = 2.5 * s;
  for (const cv::Vec6f& t : triangles) {
    int v[3];
    bool ok = true;
    for (int k = 0; k < 3 && ok; ++k) {
      int edge = 0, vertex = 0;
      const int located = subdiv.locate(cv::Point2f(t[2 * k], t[2 * k + 1]), edge, vertex);
      ok = located == cv::Subdiv2D::PTLOC_VERTEX && vertex >= 0 && vertex < static_cast<int>(vertex_of.size()) &&
           vertex_of[static_cast<size_t>(vertex)] >= 0;
      if (ok) v[k] = vertex_of[static_cast<size_t>(vertex)];
    }
    if (!ok) continue;
    const cv::Vec2d a = out.material[static_cast<size_t>(v[0])], b = out.material[static_cast<size_t>(v[1])],
                    c = out.material[static_cast<size_t>(v[2])];
    if (cv::norm(a - b) > longest || cv::norm(b - c) > longest || cv::norm(c - a) > longest) continue;
    if (!keep((a + b + c) / 3)) continue;
    // Counter-clockwise seen from the camera (y down in the image: clockwise in material x, y).
    const double cross = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
    out.mesh.faces.emplace_back(v[0], cross < 0 ? v[1] : v[2], cross < 0 ? v[2] : v[1]);
  }
  if (out.mesh.faces.empty()) return Status::Error("neutral mesh: no triangle on the face");
  return out;
}

Eigen::Vector3f HeadToTemplate(const Eigen::Vector3f& p) { return {p.x() / 1000, -p.y() / 1000, -p.z() / 1000}; }
Eigen::Vector3f TemplateToHead(const Eigen::Vector3f& p) { return {p.x() * 1000, -p.y() * 1000, -p.z() * 1000}; }

}  // namespace articula::sim
