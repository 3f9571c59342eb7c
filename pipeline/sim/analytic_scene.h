// Analytic scenes: planes, spheres and axis-aligned boxes in camera
// coordinates (mm), ray-cast exactly, and the talking head as a height field
// (FaceScene). pattern_renderer.h renders them exactly but slowly: closed-form
// ground truth for the codec, triangulation and CLI tests, the reference the
// fast head renderer (head_renderer.h) is checked against, and the
// reconstruction benchmarks' DemoScene. The virtual rig (rig_simulator.h)
// films the head with head_renderer.h instead.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "pipeline/sim/head_height_map.h"

namespace articula::sim {

struct Plane {
  cv::Vec3d point, normal;  // normal need not be unit
  double albedo = 0.8;
};
struct Sphere {
  cv::Vec3d centre;
  double radius = 50;
  double albedo = 0.8;
};
struct Box {  // axis-aligned
  cv::Vec3d min, max;
  double albedo = 0.8;
};

struct Hit {
  double distance = 0;  // along the (not necessarily unit) ray direction
  cv::Vec3d point, normal;  // unit normal facing the ray origin
  double albedo = 0;
  int primitive = -1;   // index over planes, then spheres, boxes, heads
};

struct Scene {
  std::vector<Plane> planes;
  std::vector<Sphere> spheres;
  std::vector<Box> boxes;
  std::vector<PlacedHead> heads;  // the talking head, as a height field
  // Relative albedo variation (a smooth pattern in x, y), 0 for uniform.
  double albedo_variation = 0.0;

  // Nearest hit of o + s d with s in (s_min, s_max).
  bool Intersect(const cv::Vec3d& o, const cv::Vec3d& d, double s_min, double s_max, Hit* hit) const;
};

Scene PlaneScene();   // a plane tilted 20 degrees about y, 500 mm away
Scene SphereScene();  // a 70 mm sphere at 480 mm in front of a plane at 600 mm (shadows, limbs)
Scene StepScene();    // a box whose front face is 30 mm in front of a plane at 560 mm
Scene DemoScene();    // head-sized sphere with a nose, a shoulder box and a back wall
// The parametric head (front plane 520 mm from the camera; the nose tip at
// about 500 mm, where the rig's axes converge) in front of a wall at 680 mm.
Scene FaceScene(const HeadPose& pose = HeadPose());

}  // namespace articula::sim
