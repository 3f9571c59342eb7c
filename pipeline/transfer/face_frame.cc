#include "pipeline/transfer/face_frame.h"

#include <algorithm>
#include <cmath>

namespace articula::transfer {

bool FaceFrameOptions::IsValid(std::string* error) const {
  if ((units != "auto" && units != "mm" && units != "m") || (up != "auto" && up != "+y" && up != "-y") ||
      (facing != "auto" && facing != "+z" && facing != "-z")) {
    *error = "units mm|m|auto, up +y|-y|auto and facing +z|-z|auto expected";
    return false;
  }
  return true;
}

Eigen::Vector3f FaceFrame::ToHead(const Eigen::Vector3f& t) const {
  return rotation * (static_cast<float>(to_mm) * t);
}
Eigen::Vector3f FaceFrame::ToTarget(const Eigen::Vector3f& h) const {
  return (rotation.transpose() * h) / static_cast<float>(to_mm);
}

namespace {

// The head rotation for up = su * y and facing = sf * z (a proper rotation).
Eigen::Matrix3f Rotation(int su, int sf) {
  Eigen::Matrix3f r = Eigen::Matrix3f::Zero();
  r(0, 0) = static_cast<float>(su * sf);
  r(1, 1) = static_cast<float>(-su);
  r(2, 2) = static_cast<float>(-sf);
  return r;
}

// How far the extreme vertex along -z (towards the viewer, head
// coordinates) stands out of the ring 15-25 mm around it.
// A tip on the face's rim (the extreme of a mask seen from behind) is no
// nose: the tip must lie inside the middle of the face's extent.
struct Tip {
  Eigen::Vector3f at;
  double prominence = -1e9;
  bool interior = false;
};
Tip Prominence(const std::vector<Eigen::Vector3f>& head) {
  Tip t;
  size_t best = 0;
  Eigen::Vector3f lo = head[0], hi = head[0];
  for (size_t i = 1; i < head.size(); ++i) {
    if (head[i].z() < head[best].z()) best = i;
    lo = lo.cwiseMin(head[i]);
    hi = hi.cwiseMax(head[i]);
  }
  t.at = head[best];
  const Eigen::Vector3f centre = (lo + hi) / 2, half = (hi - lo) / 2;
  t.interior = std::abs(t.at.x() - centre.x()) < 0.35f * half.x() && std::abs(t.at.y() - centre.y()) < 0.5f * half.y();
  double sum = 0;
  int n = 0;
  for (const Eigen::Vector3f& p : head) {
    const double r = std::hypot(p.x() - t.at.x(), p.y() - t.at.y());
    if (r >= 15 && r <= 25) {
      sum += p.z();
      ++n;
    }
  }
  if (n > 10) t.prominence = sum / n - t.at.z();
  return t;
}

}  // namespace

Expected<FaceFrame> FindFaceFrame(const Mesh& target, const std::string& name, const FaceFrameOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) return Status::Error(name + ": " + error);
  if (target.vertices_mm.size() < 100 || target.faces.empty())
    return Status::Error(name + ": " + std::to_string(target.vertices_mm.size()) + " vertices and " +
                         std::to_string(target.faces.size()) + " faces: not a face mesh");
  Eigen::Vector3f lo = target.vertices_mm[0], hi = lo;
  for (const Eigen::Vector3f& v : target.vertices_mm) {
    if (!v.allFinite()) return Status::Error(name + ": a vertex that is not finite");
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  FaceFrame f;
  const double across = (hi - lo).norm();
  if (options.units == "auto") {
    if (across >= 0.05 && across <= 1.0) {
      f.units = "m";
    } else if (across >= 50 && across <= 1000) {
      f.units = "mm";
    } else {
      return Status::Error(name + ": " + std::to_string(across) +
                           " units across, not a face in metres (0.05-1) or millimetres (50-1000): pass --units mm or m");
    }
  } else {
    f.units = options.units;
  }
  f.to_mm = f.units == "m" ? 1000 : 1;
  const auto in_head = [&](int su, int sf) {
    std::vector<Eigen::Vector3f> h;
    h.reserve(target.vertices_mm.size());
    const Eigen::Matrix3f r = Rotation(su, sf);
    for (const Eigen::Vector3f& v : target.vertices_mm) h.push_back(r * (static_cast<float>(f.to_mm) * v));
    return h;
  };
  // Facing: the side whose extreme is a nose (up does not change depth).
  int sf = 0;
  Tip tip;
  if (options.facing == "auto") {
    Tip plus = Prominence(in_head(1, 1)), minus = Prominence(in_head(1, -1));
    if (!plus.interior) plus.prominence = -1e9;
    if (!minus.interior) minus.prominence = -1e9;
    const bool clear = std::max(plus.prominence, minus.prominence) >= 5 &&
                       std::abs(plus.prominence - minus.prominence) >= 3;
    if (!clear)
      return Status::Error(name + ": no nose stands out of the middle of the face on either side along z: "
                           "pass --facing +z or -z");
    sf = plus.prominence > minus.prominence ? 1 : -1;
  } else {
    sf = options.facing == "+z" ? 1 : -1;
  }
  f.facing = sf > 0 ? "+z" : "-z";
  // Up: below the tip (head y larger) the midline falls away steeply.
  int su = 0;
  {
    const std::vector<Eigen::Vector3f> h = in_head(1, sf);
    tip = Prominence(h);
    double below = 0, above = 0;
    int nb = 0, na = 0;
    for (const Eigen::Vector3f& p : h) {
      if (std::abs(p.x() - tip.at.x()) > 4) continue;
      const double dy = p.y() - tip.at.y();
      if (dy >= 8 && dy <= 14) {
        below += p.z();
        ++nb;
      } else if (dy <= -8 && dy >= -14) {
        above += p.z();
        ++na;
      }
    }
    const double asymmetry = nb > 0 && na > 0 ? below / nb - above / na : 0;  // > 0: y down is down (up = +y)
    if (options.up == "auto") {
      if (nb == 0 || na == 0 || std::abs(asymmetry) < 3)
        return Status::Error(name + ": cannot tell up from down along the nose (" + std::to_string(asymmetry) +
                             " mm): pass --up +y or -y");
      su = asymmetry > 0 ? 1 : -1;
    } else {
      su = options.up == "+y" ? 1 : -1;
    }
    f.profile_asymmetry_mm = su * asymmetry;
  }
  f.up = su > 0 ? "+y" : "-y";
  f.rotation = Rotation(su, sf);
  const Tip final_tip = Prominence(in_head(su, sf));
  f.nose_tip_head = final_tip.at;
  f.nose_prominence_mm = final_tip.prominence;
  return f;
}

}  // namespace articula::transfer
