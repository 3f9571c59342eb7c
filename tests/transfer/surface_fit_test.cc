// The surface fit on the rig's own face: a copy turned, moved and scaled is
// found again by the similarity step, and a second person's face is met by
// the non-rigid step (every fitted vertex on the target surface).
#include <cmath>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "pipeline/sim/head_model.h"
#include "pipeline/sim/neutral_mesh.h"
#include "pipeline/transfer/face_frame.h"
#include "pipeline/transfer/point_index.h"
#include "pipeline/transfer/surface_fit.h"

namespace articula::transfer {
namespace {

Mesh Face(const sim::Identity& id, double spacing, uint32_t seed) {
  sim::NeutralMeshOptions o;
  o.spacing_mm = spacing;
  o.seed = seed;
  return sim::MakeNeutralMesh(sim::HeadModel(id), o)->mesh;
}

Eigen::Vector3f NoseTip(const Mesh& m) {
  FaceFrameOptions o;
  o.units = "mm";
  o.up = "-y";
  o.facing = "-z";
  return FindFaceFrame(m, "face", o)->nose_tip_head;
}

TEST(SurfaceFit, FindsATurnedMovedScaledCopy) {
  const Mesh source = Face({}, 2.0, 1);
  Mesh target = Face({}, 1.6, 2);  // the same face, other samples
  const Eigen::Matrix3f r = Eigen::AngleAxisf(0.05f, Eigen::Vector3f(0.2f, 1, 0.1f).normalized()).toRotationMatrix();
  const float scale = 1.08f;
  const Eigen::Vector3f shift(4, -3, 12);
  for (Eigen::Vector3f& v : target.vertices_mm) v = scale * (r * v) + shift;
  // Converged (the default stops at 40 iterations: on another person's face
  // the similarity is only the non-rigid step's start).
  SurfaceFitOptions converged;
  converged.rigid_iterations = 200;
  auto fit = FitSurface(source, target, NoseTip(source), NoseTip(target), converged);
  ASSERT_TRUE(fit) << fit.message();
  EXPECT_NEAR(fit->similarity.scale, scale, 0.01);
  const double angle = Eigen::AngleAxisd(fit->similarity.rotation * r.cast<double>().transpose()).angle();
  EXPECT_LT(angle * 180 / M_PI, 0.5);
  // The samples differ (1.6 against 2 mm apart), so the nearest-vertex
  // pairs are off by up to ~1 mm; the tangent-plane fit is much closer.
  EXPECT_LT(fit->rigid_rms_mm, 1.0);
  EXPECT_LT(fit->rms_mm, 0.1);
  EXPECT_GT(fit->plausible, 0.9);
}

TEST(SurfaceFit, MeetsAnotherPersonsFace) {
  const Mesh source = Face({}, 2.0, 1), target = Face(sim::Identity::PersonB(), 1.6, 2);
  auto fit = FitSurface(source, target, NoseTip(source), NoseTip(target));
  ASSERT_TRUE(fit) << fit.message();
  EXPECT_GT(fit->plausible, 0.9);
  // B's lips are 1.8 mm fuller and its nose 5 mm higher; the membrane at its
  // last stiffness leaves a fifth of a millimetre (measured 0.21).
  EXPECT_LT(fit->rms_mm, 0.25);
  // The fitted nose tip lands on B's (a landmark pair of the fit).
  const PointIndex fitted(fit->fitted);
  const PointIndex::Hit h = fitted.Nearest(NoseTip(target));
  EXPECT_LT(std::sqrt(h.distance_sq), 3.0f);
  SurfaceFitOptions bad;
  bad.stiffness.clear();
  EXPECT_FALSE(FitSurface(source, target, NoseTip(source), NoseTip(target), bad));
}

}  // namespace
}  // namespace articula::transfer
