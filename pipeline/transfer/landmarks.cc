#include "pipeline/transfer/landmarks.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>

#include <nlohmann/json.hpp>

namespace articula::transfer {

namespace {

std::string Point(const Eigen::Vector3f& p) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.1f, %.1f, %.1f)", p.x(), p.y(), p.z());
  return buf;
}

Expected<Eigen::Vector3f> ReadPoint(const nlohmann::json& value, const std::string& what) {
  if (!value.is_array() || value.size() != 3)
    return Status::Error(what + ": expected a point [x, y, z]");
  Eigen::Vector3f p;
  for (int c = 0; c < 3; ++c) {
    if (!value[static_cast<size_t>(c)].is_number()) return Status::Error(what + ": expected a point [x, y, z] of numbers");
    p[c] = value[static_cast<size_t>(c)].get<float>();
    if (!std::isfinite(p[c])) return Status::Error(what + ": not finite");
  }
  return p;
}

}  // namespace

Expected<FaceLandmarks> ReadLandmarks(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Status::Error(path + ": cannot open the landmarks file");
  std::stringstream text;
  text << in.rdbuf();
  nlohmann::json j = nlohmann::json::parse(text.str(), nullptr, false);
  if (j.is_discarded()) return Status::Error(path + ": not JSON (expected {\"nose_tip\": [x, y, z], ...})");
  if (!j.is_object()) return Status::Error(path + ": expected a JSON object of landmarks");
  FaceLandmarks out;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string what = path + ": " + it.key();
    if (it.key() == "nose_tip" || it.key() == "chin") {
      auto p = ReadPoint(it.value(), what);
      if (!p) return p.status();
      (it.key() == "chin" ? out.chin : out.nose_tip) = *p;
    } else if (it.key() == "mouth_corners") {
      if (!it.value().is_array() || it.value().size() != 2) return Status::Error(what + ": expected two points");
      for (const nlohmann::json& c : it.value()) {
        auto p = ReadPoint(c, what);
        if (!p) return p.status();
        out.mouth_corners.push_back(*p);
      }
    } else {
      return Status::Error(what + ": unknown landmark (nose_tip, mouth_corners, chin)");
    }
  }
  if (out.empty()) return Status::Error(path + ": no landmarks (nose_tip, mouth_corners, chin)");
  return out;
}

std::string LandmarksJson(const FaceLandmarks& landmarks) {
  nlohmann::json j = nlohmann::json::object();
  const auto point = [](const Eigen::Vector3f& p) { return nlohmann::json::array({p.x(), p.y(), p.z()}); };
  if (landmarks.nose_tip) j["nose_tip"] = point(*landmarks.nose_tip);
  if (landmarks.mouth_corners.size() == 2)
    j["mouth_corners"] = nlohmann::json::array({point(landmarks.mouth_corners[0]), point(landmarks.mouth_corners[1])});
  if (landmarks.chin) j["chin"] = point(*landmarks.chin);
  return j.dump(2) + "\n";
}

Status CheckLandmarks(const Mesh& target_head, const FaceLandmarks& head, const std::string& name,
                      const LandmarkCheckOptions& options) {
  const auto nearest = [&](const Eigen::Vector3f& p) {
    float best = std::numeric_limits<float>::infinity();
    for (const Eigen::Vector3f& v : target_head.vertices_mm) best = std::min(best, (v - p).squaredNorm());
    return std::sqrt(best);
  };
  const auto on_surface = [&](const Eigen::Vector3f& p, const std::string& what) -> Status {
    const float d = nearest(p);
    if (d > options.on_surface_mm) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.1f mm", d);
      return Status::Error(name + ": landmark " + what + " is " + buf + " off the mesh (units or axes not the mesh's?)");
    }
    return Status::Ok();
  };
  if (head.nose_tip) {
    if (Status s = on_surface(*head.nose_tip, "nose_tip"); !s) return s;
    float front = head.nose_tip->z();
    for (const Eigen::Vector3f& v : target_head.vertices_mm)
      if ((v - *head.nose_tip).head<2>().norm() <= options.tip_radius_mm) front = std::min(front, v.z());
    if (head.nose_tip->z() - front > options.tip_slack_mm) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.1f mm", head.nose_tip->z() - front);
      return Status::Error(name + ": landmark nose_tip is not a tip: the surface within " +
                           std::to_string(static_cast<int>(options.tip_radius_mm)) + " mm stands " + buf +
                           " further out (pass --facing if the mesh faces the other way)");
    }
  }
  if (!head.mouth_corners.empty()) {
    if (head.mouth_corners.size() != 2) return Status::Error(name + ": mouth_corners: expected two points");
    for (const Eigen::Vector3f& c : head.mouth_corners)
      if (Status s = on_surface(c, "mouth corner " + Point(c)); !s) return s;
    if (head.nose_tip) {
      const Eigen::Vector3f& tip = *head.nose_tip;
      const Eigen::Vector3f &a = head.mouth_corners[0], &b = head.mouth_corners[1];
      if ((a.x() - tip.x()) * (b.x() - tip.x()) >= 0)
        return Status::Error(name + ": landmarks mouth_corners are not either side of the nose tip");
      if (a.y() <= tip.y() || b.y() <= tip.y())
        return Status::Error(name + ": landmarks mouth_corners are not below the nose tip (pass --up if the mesh is upside down)");
    }
  }
  if (head.chin) {
    if (Status s = on_surface(*head.chin, "chin"); !s) return s;
    for (const Eigen::Vector3f& c : head.mouth_corners)
      if (head.chin->y() <= c.y()) return Status::Error(name + ": landmark chin is not below the mouth corners");
    if (head.nose_tip && head.chin->y() <= head.nose_tip->y())
      return Status::Error(name + ": landmark chin is not below the nose tip (pass --up if the mesh is upside down)");
  }
  return Status::Ok();
}

}  // namespace articula::transfer
