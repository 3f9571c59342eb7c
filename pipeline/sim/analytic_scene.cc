#include "pipeline/sim/analytic_scene.h"

#include <cmath>
#include <limits>

namespace articula::sim {

namespace {

double AlbedoAt(const Scene& s, double base, const cv::Vec3d& p) {
  if (s.albedo_variation == 0) return base;
  return base * (1.0 + s.albedo_variation * std::sin(0.21 * p[0]) * std::sin(0.17 * p[1] + 0.5));
}

}  // namespace

bool Scene::Intersect(const cv::Vec3d& o, const cv::Vec3d& d, double s_min, double s_max, Hit* hit) const {
  double best = s_max;
  bool found = false;
  int index = 0;
  auto take = [&](double s, const cv::Vec3d& n, double albedo, int id) {
    if (s > s_min && s < best) {
      best = s;
      found = true;
      hit->distance = s;
      hit->point = o + s * d;
      cv::Vec3d nn = cv::normalize(n);
      if (nn.dot(d) > 0) nn = -nn;
      hit->normal = nn;
      hit->albedo = albedo;
      hit->primitive = id;
    }
  };
  for (const Plane& p : planes) {
    const double den = p.normal.dot(d);
    if (std::abs(den) > 1e-12) take(p.normal.dot(p.point - o) / den, p.normal, p.albedo, index);
    ++index;
  }
  for (const Sphere& sp : spheres) {
    const cv::Vec3d oc = o - sp.centre;
    const double a = d.dot(d), b = oc.dot(d), c = oc.dot(oc) - sp.radius * sp.radius;
    const double disc = b * b - a * c;
    if (disc >= 0) {
      const double r = std::sqrt(disc);
      for (double s : {(-b - r) / a, (-b + r) / a})
        if (s > s_min) {
          take(s, o + s * d - sp.centre, sp.albedo, index);
          break;
        }
    }
    ++index;
  }
  for (const Box& bx : boxes) {
    double t0 = -std::numeric_limits<double>::infinity(), t1 = std::numeric_limits<double>::infinity();
    int axis0 = 0;
    bool miss = false;
    for (int k = 0; k < 3 && !miss; ++k) {
      if (std::abs(d[k]) < 1e-15) {
        miss = o[k] < bx.min[k] || o[k] > bx.max[k];
        continue;
      }
      double a = (bx.min[k] - o[k]) / d[k], b = (bx.max[k] - o[k]) / d[k];
      if (a > b) std::swap(a, b);
      if (a > t0) {
        t0 = a;
        axis0 = k;
      }
      t1 = std::min(t1, b);
    }
    if (!miss && t0 <= t1) {
      cv::Vec3d n(0, 0, 0);
      n[axis0] = 1;
      take(t0, n, bx.albedo, index);
    }
    ++index;
  }
  if (found) hit->albedo = AlbedoAt(*this, hit->albedo, hit->point);
  for (const PlacedHead& head : heads) {
    double sh = 0, albedo = 0;
    cv::Vec3d n;
    // The head carries its own albedo (markers, lips, teeth): no variation added.
    if (head.Intersect(o, d, s_min, best, &sh, &n, &albedo)) {
      take(sh, n, albedo, index);
      found = true;
    }
    ++index;
  }
  return found;
}

Scene PlaneScene() {
  Scene s;
  const double a = 20.0 * CV_PI / 180.0;
  s.planes.push_back({cv::Vec3d(0, 0, 500), cv::Vec3d(std::sin(a), 0, -std::cos(a)), 0.8});
  s.albedo_variation = 0.15;
  return s;
}

Scene SphereScene() {
  Scene s;
  s.planes.push_back({cv::Vec3d(0, 0, 600), cv::Vec3d(0, 0, -1), 0.7});
  s.spheres.push_back({cv::Vec3d(0, 0, 480), 70, 0.85});
  return s;
}

Scene StepScene() {
  Scene s;
  s.planes.push_back({cv::Vec3d(0, 0, 560), cv::Vec3d(0, 0, -1), 0.75});
  s.boxes.push_back({cv::Vec3d(-200, -200, 530), cv::Vec3d(0, 200, 560), 0.8});
  return s;
}

Scene DemoScene() {
  Scene s;
  s.planes.push_back({cv::Vec3d(0, 0, 680), cv::Vec3d(0, 0, -1), 0.6});
  s.spheres.push_back({cv::Vec3d(0, -10, 540), 85, 0.85});   // head
  s.spheres.push_back({cv::Vec3d(0, 5, 458), 14, 0.85});     // nose
  s.boxes.push_back({cv::Vec3d(-140, 80, 560), cv::Vec3d(140, 200, 640), 0.75});  // shoulders
  s.albedo_variation = 0.1;
  return s;
}

Scene FaceScene(const HeadPose& pose) {
  Scene s;
  s.planes.push_back({cv::Vec3d(0, 0, 680), cv::Vec3d(0, 0, -1), 0.6});
  static const HeadModel head;
  PlacedHead placed;
  placed.map = BuildHeightMap(head, pose);
  placed.cam_from_head_translation_mm = cv::Vec3d(0, 0, 520);
  s.heads.push_back(placed);
  return s;
}

}  // namespace articula::sim
