// Registration against the virtual rig's ground truth: a speaking, swaying,
// blinking head registered frame by frame to its first 3D frame.
//
// Pose. The true motion of frame k relative to the reference is
// C_k * C_0^-1 (C the camera-from-head pose). Rotation error is the angle
// between the two rotations; translation error is where the two poses put
// the face's centre (the reference markers' centroid), because a pose's
// translation alone mixes in the rotation error times the 520 mm lever to
// the camera's origin.
//
// Dense correspondence. Every reference vertex has material coordinates
// (where it sat on the neutral face: the truth's surface_xy at the pixel
// the vertex projects to in the reference). In frame k that material point
// truly is at C_k * SkinToHead(xy, pose_k); registration places the vertex
// at pose_k_estimated * shape_k. The distance between them is the error.
// Excluded, as the issue says: the mouth interior (teeth, tongue and cavity
// have no material coordinates, nor do the eyeballs) and the 3-cell band at
// the crop's edge; vertices whose reference pixel straddles two materials
// (their material coordinates are not one point) are skipped too.
#include "pipeline/register/registration.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tests/support/virtual_rig.h"

namespace articula::reg {
namespace {

using articula::testing::VirtualRig;

RigidPose TruePose(const sim::GroupTruth& ref, const sim::GroupTruth& frame) {
  Eigen::Matrix3d r0, rk;
  Eigen::Vector3d t0, tk;
  for (int i = 0; i < 3; ++i) {
    t0[i] = ref.pose.cam_from_head_translation_mm[i];
    tk[i] = frame.pose.cam_from_head_translation_mm[i];
    for (int j = 0; j < 3; ++j) {
      r0(i, j) = ref.pose.cam_from_head_rotation(i, j);
      rk(i, j) = frame.pose.cam_from_head_rotation(i, j);
    }
  }
  RigidPose p;
  p.rotation = rk * r0.transpose();
  p.translation = tk - p.rotation * t0;
  return p;
}

Eigen::Vector3d CamFromHead(const sim::GroupTruth& t, const cv::Vec3d& h) {
  const cv::Vec3d c = t.pose.cam_from_head_rotation * h + t.pose.cam_from_head_translation_mm;
  return {c[0], c[1], c[2]};
}

// The truth's material coordinates at a sub-pixel position: bilinear over
// four neighbours that all have them and agree within 1.5 mm.
bool MaterialAt(const cv::Mat2f& xy, const cv::Point2d& p, cv::Vec2d* out) {
  const int x = static_cast<int>(std::floor(p.x)), y = static_cast<int>(std::floor(p.y));
  if (x < 0 || y < 0 || x + 1 >= xy.cols || y + 1 >= xy.rows) return false;
  const cv::Vec2f a = xy(y, x), b = xy(y, x + 1), c = xy(y + 1, x), d = xy(y + 1, x + 1);
  for (const auto& v : {a, b, c, d})
    if (!std::isfinite(v[0]) || cv::norm(v - a) > 1.5) return false;
  const double fx = p.x - x, fy = p.y - y;
  for (int i = 0; i < 2; ++i)
    (*out)[i] = (1 - fy) * ((1 - fx) * a[i] + fx * b[i]) + fy * ((1 - fx) * c[i] + fx * d[i]);
  return true;
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())))];
}

const CylinderGrid* ref_grid = nullptr;
const std::vector<cv::Point>* ref_vertex_cells = nullptr;

struct Evaluated {
  std::vector<double> errors_mm, floor_mm, flow_err;
  int vertices = 0, placed = 0;
};

// The reference vertices that can be scored, with their material
// coordinates.
struct Scorable {
  std::vector<int> index;
  std::vector<cv::Vec2d> material;
};

Scorable ScorableVertices(const ReferenceFace& ref, const sim::GroupTruth& truth0) {
  cv::Mat1b inner;
  cv::erode(ref.crop, inner, cv::getStructuringElement(cv::MORPH_RECT, {7, 7}));  // 3 cells each way
  Scorable s;
  for (size_t i = 0; i < ref.vertex_cells.size(); ++i) {
    if (!inner(ref.vertex_cells[i])) continue;
    const Eigen::Vector3d p = ref.mesh.vertices_mm[i].cast<double>();
    const cv::Point2d px(ref.camera_matrix(0, 0) * p.x() / p.z() + ref.camera_matrix(0, 2),
                         ref.camera_matrix(1, 1) * p.y() / p.z() + ref.camera_matrix(1, 2));
    cv::Vec2d m;
    if (!MaterialAt(truth0.truth.surface_xy, px, &m)) continue;
    s.index.push_back(static_cast<int>(i));
    s.material.push_back(m);
  }
  return s;
}

Evaluated Score(const Scorable& s, const sim::HeadModel& head, const sim::GroupTruth& truth,
                const FrameRegistration& reg) {
  Evaluated e;
  for (size_t j = 0; j < s.index.size(); ++j) {
    const size_t i = static_cast<size_t>(s.index[j]);
    ++e.vertices;
    if (!reg.vertex_valid[i]) continue;
    ++e.placed;
    const Eigen::Vector3d shape(reg.shape[3 * i], reg.shape[3 * i + 1], reg.shape[3 * i + 2]);
    const Eigen::Vector3d placed = reg.pose.rotation * shape + reg.pose.translation;
    const Eigen::Vector3d truth_point = CamFromHead(truth, head.SkinToHead(s.material[j], truth.pose.head));
    e.errors_mm.push_back((placed - truth_point).norm());
    if (std::getenv("REG_DEBUG")) {
      // The floor: the vertex placed where the truth says, on the measured surface.
      const RigidPose inv = Inverse(reg.pose);
      double radius = 0, grey = 0;
      const cv::Point2d cell = ref_grid->CellOf(inv.rotation * truth_point + inv.translation, &radius);
      if (SampleCylinder(reg.image, cell.x, cell.y, &radius, &grey)) {
        const Eigen::Vector3d q = reg.pose.rotation * ref_grid->PointAt(cell.x, cell.y, radius) + reg.pose.translation;
        e.floor_mm.push_back((q - truth_point).norm());
        const cv::Point c = ref_vertex_cells->at(i);
        const cv::Vec2f f = reg.flow.flow(c);
        e.flow_err.push_back(std::hypot(c.x + f[0] - cell.x, c.y + f[1] - cell.y));
        if (std::getenv("REG_CHIN") && c.y > 330 && c.x % 40 == 0 && c.y % 10 == 0)
          std::printf("  chin cell %d,%d: true move %.1f,%.1f estimated %.1f,%.1f confident %d valid %d\n", c.x, c.y,
                      cell.x - c.x, cell.y - c.y, f[0], f[1], int(reg.flow.confident(c)), int(reg.image.valid(c)));
      }
    }
  }
  return e;
}

TEST(Registration, ASpeakingHeadAgainstGroundTruth) {
  VirtualRig rig(true, sim::HeadMotionOptions(), 11);
  ASSERT_TRUE(rig.ok());
  const RegistrationOptions options;
  DepthField d0;
  sim::GroupTruth t0;
  rig.Reconstruct(0, &d0, &t0);
  auto ref = MakeReference(d0, rig.sim().calibration().camera_matrix, options);
  ASSERT_TRUE(ref) << ref.message();
  std::printf("reference: %zu markers (%d rigid, %d mouth), grid %dx%d, %zu vertices, %zu faces\n", ref->markers.size(),
              ref->roles.rigid_count, ref->roles.mouth_count, ref->grid.cols, ref->grid.rows, ref->vertex_cells.size(),
              ref->mesh.faces.size());
  if (std::getenv("REG_DEBUG"))
    for (size_t i = 0; i < ref->markers.size(); ++i) {
      double best = 1e9;
      size_t bj = 0;
      for (size_t j = 0; j < t0.markers.size(); ++j) {
        const double e = cv::norm(t0.markers[j].pixel - ref->markers[i].pixel);
        if (e < best) best = e, bj = j;
      }
      const cv::Vec3d tp = t0.markers[bj].point_mm;
      std::printf("marker %zu (truth %zu) rigid %d: pixel error %.2f, 3D error %.3f mm (dz %.3f)\n", i, bj,
                  int(ref->roles.rigid[i]), best, (ref->marker_points[i] - Eigen::Vector3d(tp[0], tp[1], tp[2])).norm(),
                  ref->marker_points[i].z() - tp[2]);
    }
  const Scorable scorable = ScorableVertices(*ref, t0);
  ref_grid = &ref->grid;
  ref_vertex_cells = &ref->vertex_cells;
  ASSERT_GT(scorable.index.size(), ref->vertex_cells.size() / 2);
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& p : ref->marker_points) centre += p;
  centre /= static_cast<double>(ref->marker_points.size());

  Registrar registrar(*ref, options, ReferenceMarkers(*ref));
  // 2.2 s: the blink at 0.6 s, "aa" at 1.24 s and "ae" at 2.0 s.
  const int frames = 88;
  std::vector<double> all, open, blink, medians;
  double worst_rot = 0, worst_trans = 0;
  StepTimes sum;
  FrameRegistration reg;
  for (int g = 1; g <= frames; ++g) {
    DepthField d;
    sim::GroupTruth t;
    rig.Reconstruct(static_cast<uint64_t>(g), &d, &t);
    const Status s = registrar.Register(d, &reg);
    ASSERT_TRUE(s) << "3D frame " << g << ": " << s.message();
    const RigidPose truth = TruePose(t0, t);
    worst_rot = std::max(worst_rot, RotationAngleDeg(truth.rotation, reg.pose.rotation));
    if (std::getenv("REG_DEBUG") && RotationAngleDeg(truth.rotation, reg.pose.rotation) > 0.15)
      std::printf("frame %d rotation error %.3f deg, %d inliers, rms %.3f, blink %.2f\n", g,
                  RotationAngleDeg(truth.rotation, reg.pose.rotation), reg.rigid.inliers, reg.rigid.rms_mm,
                  t.pose.head.blink);
    worst_trans = std::max(worst_trans, ((reg.pose.rotation * centre + reg.pose.translation) -
                                         (truth.rotation * centre + truth.translation)).norm());
    const Evaluated e = Score(scorable, rig.sim().head(), t, reg);
    const double aperture = rig.sim().head().Mouth(t.pose.head).aperture_mm();
    all.insert(all.end(), e.errors_mm.begin(), e.errors_mm.end());
    if (aperture > 8) open.insert(open.end(), e.errors_mm.begin(), e.errors_mm.end());
    if (t.pose.head.blink > 0.3) blink.insert(blink.end(), e.errors_mm.begin(), e.errors_mm.end());
    medians.push_back(Percentile(e.errors_mm, 0.5));
    if (std::getenv("REG_DEBUG") && (g % 8 == 0 || aperture > 10))
      std::printf("frame %d floor median %.3f p95 %.3f mm; flow error median %.2f p95 %.2f cells\n", g,
                  Percentile(e.floor_mm, 0.5), Percentile(e.floor_mm, 0.95), Percentile(e.flow_err, 0.5),
                  Percentile(e.flow_err, 0.95));
    const StepTimes& st = reg.times;
    sum = {sum.track_ms + st.track_ms, sum.rigid_ms + st.rigid_ms, sum.preprocess_ms + st.preprocess_ms,
           sum.map_ms + st.map_ms, sum.flow_ms + st.flow_ms, sum.sample_ms + st.sample_ms};
    if (std::getenv("REG_DEBUG") && (g % 16 == 0 || g == 49)) {
      cv::Mat1b img(ref->grid.rows, ref->grid.cols, uint8_t{0});
      size_t q = 0;
      for (size_t j = 0; j < scorable.index.size(); ++j) {
        const size_t i = static_cast<size_t>(scorable.index[j]);
        if (!reg.vertex_valid[i]) continue;
        const double err = e.errors_mm[q++];
        cv::rectangle(img, cv::Rect(ref->vertex_cells[i].x, ref->vertex_cells[i].y, 2, 2),
                      cv::Scalar(std::min(255.0, 20 + err * 50)), cv::FILLED);
      }
      cv::imwrite("/tmp/reg_err_" + std::to_string(g) + ".png", img);
      cv::Mat1b grey;
      reg.image.grey.convertTo(grey, CV_8U);
      cv::imwrite("/tmp/reg_grey_" + std::to_string(g) + ".png", grey);
      std::printf("frame %d pose error %.3f deg, %d rigid inliers rms %.3f\n", g,
                  RotationAngleDeg(truth.rotation, reg.pose.rotation), reg.rigid.inliers, reg.rigid.rms_mm);
    }
    if (g % 8 == 0 || aperture > 8)
      std::printf("frame %2d: aperture %5.1f mm blink %.2f: %d of %d scored vertices placed, median %.3f p95 %.3f mm\n",
                  g, aperture, t.pose.head.blink, e.placed, e.vertices, Percentile(e.errors_mm, 0.5),
                  Percentile(e.errors_mm, 0.95));
    EXPECT_GE(e.placed, 0.97 * e.vertices) << "frame " << g;
  }
  std::printf("pose: worst rotation error %.3f deg, worst translation error %.3f mm\n", worst_rot, worst_trans);
  std::printf("correspondence over %d frames: median %.3f p95 %.3f mm; mouth open > 8 mm: median %.3f p95 %.3f "
              "(%zu); blinking: median %.3f p95 %.3f (%zu)\n",
              frames, Percentile(all, 0.5), Percentile(all, 0.95), Percentile(open, 0.5), Percentile(open, 0.95),
              open.size(), Percentile(blink, 0.5), Percentile(blink, 0.95), blink.size());
  std::printf("mean ms per frame: track %.2f rigid %.2f preprocess %.2f map %.2f flow %.2f sample %.2f\n",
              sum.track_ms / frames, sum.rigid_ms / frames, sum.preprocess_ms / frames, sum.map_ms / frames,
              sum.flow_ms / frames, sum.sample_ms / frames);
  // The bounds.
  EXPECT_LE(worst_rot, 0.2);
  EXPECT_LE(worst_trans, 0.3);
  EXPECT_LE(Percentile(all, 0.5), 0.5);
  EXPECT_LE(Percentile(all, 0.95), 1.5);
  ASSERT_FALSE(open.empty()) << "the sentence should open the mouth past 8 mm";
  EXPECT_LE(Percentile(open, 0.5), 0.5);
  EXPECT_LE(Percentile(open, 0.95), 1.5);
  ASSERT_FALSE(blink.empty()) << "the head should blink at 0.6 s";
  EXPECT_LE(Percentile(blink, 0.5), 0.5);
  EXPECT_LE(Percentile(blink, 0.95), 1.5);
}

}  // namespace
}  // namespace articula::reg
