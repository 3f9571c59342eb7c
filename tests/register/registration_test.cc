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
// Excluded, as required: the mouth interior (teeth, tongue and cavity
// have no material coordinates, nor do the eyeballs) and the 3-cell band at
// the edge of the reference's surface (vertices outside the common crop,
// which is only known at the end, are scored too: stricter); vertices
// whose reference pixel straddles two materials (their material
// coordinates are not one point) are skipped too.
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

struct Evaluated {
  std::vector<double> errors_mm;
  int vertices = 0, placed = 0;
};

// The reference vertices that can be scored, with their material
// coordinates.
struct Scorable {
  std::vector<int> index;
  std::vector<cv::Vec2d> material;
};

bool TruthPointAt(const cv::Mat3f& points, const cv::Point2d& p, Eigen::Vector3d* out) {
  const int x = static_cast<int>(std::floor(p.x)), y = static_cast<int>(std::floor(p.y));
  if (x < 0 || y < 0 || x + 1 >= points.cols || y + 1 >= points.rows) return false;
  const double fx = p.x - x, fy = p.y - y;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 2; ++i) {
      const cv::Vec3f q = points(y + j, x + i);
      if (!std::isfinite(q[2])) return false;
      sum += (i ? fx : 1 - fx) * (j ? fy : 1 - fy) * Eigen::Vector3d(q[0], q[1], q[2]);
    }
  *out = sum;
  return true;
}

// The reference pixel whose true surface point lies on the vertex's cell
// (its radial ray): Newton steps on the pixel from where the measured
// vertex projects. A vertex's surface point is the one its cell names; the
// measured vertex's depth noise moves it along the camera ray, which is
// oblique to the radial ray, so projecting it is not enough.
bool PixelOfCell(const ReferenceFace& ref, const cv::Mat3f& truth_points, const cv::Point& cell, cv::Point2d* pixel) {
  const Eigen::Vector3d v = ref.grid.PointAt(cell.x, cell.y, ref.image.radius(cell));
  cv::Point2d p(ref.camera_matrix(0, 0) * v.x() / v.z() + ref.camera_matrix(0, 2),
                ref.camera_matrix(1, 1) * v.y() / v.z() + ref.camera_matrix(1, 2));
  const auto cell_at = [&](const cv::Point2d& q, cv::Point2d* c) {
    Eigen::Vector3d t;
    if (!TruthPointAt(truth_points, q, &t)) return false;
    double r = 0;
    *c = ref.grid.CellOf(t, &r);
    return true;
  };
  for (int k = 0; k < 6; ++k) {
    cv::Point2d c, cx, cy;
    if (!cell_at(p, &c) || !cell_at(p + cv::Point2d(0.5, 0), &cx) || !cell_at(p + cv::Point2d(0, 0.5), &cy)) return false;
    const cv::Point2d miss = c - cv::Point2d(cell);
    if (std::hypot(miss.x, miss.y) < 0.01) {
      *pixel = p;
      return true;
    }
    const cv::Matx22d j((cx.x - c.x) / 0.5, (cy.x - c.x) / 0.5, (cx.y - c.y) / 0.5, (cy.y - c.y) / 0.5);
    const cv::Vec2d step = j.inv() * cv::Vec2d(miss.x, miss.y);
    p -= cv::Point2d(step[0], step[1]);
  }
  return false;
}

// The material point whose true position lies on the cell's radial ray:
// Newton steps on SkinToHead from the truth image's estimate. The rendered
// truth's surface_xy is good to ~0.2 mm (0.4 cells, measured: it is
// interpolated between traced pixels); the model itself is exact.
bool MaterialOfCell(const ReferenceFace& ref, const sim::HeadModel& head, const sim::GroupTruth& truth0,
                    const cv::Point& cell, cv::Vec2d* material) {
  const auto cell_of = [&](const cv::Vec2d& m) {
    double r = 0;
    return ref.grid.CellOf(CamFromHead(truth0, head.SkinToHead(m, truth0.pose.head)), &r);
  };
  cv::Vec2d m = *material;
  for (int k = 0; k < 8; ++k) {
    const cv::Point2d c = cell_of(m);
    const cv::Point2d miss = c - cv::Point2d(cell);
    if (std::hypot(miss.x, miss.y) < 0.005) {
      *material = m;
      return true;
    }
    const double h = 0.05;
    const cv::Point2d cx = cell_of(m + cv::Vec2d(h, 0)), cy = cell_of(m + cv::Vec2d(0, h));
    const cv::Matx22d j((cx.x - c.x) / h, (cy.x - c.x) / h, (cx.y - c.y) / h, (cy.y - c.y) / h);
    const cv::Vec2d step = j.inv() * cv::Vec2d(miss.x, miss.y);
    m -= step;
  }
  return false;
}

Scorable ScorableVertices(const ReferenceFace& ref, const sim::HeadModel& head, const sim::GroupTruth& truth0) {
  cv::Mat1b inner;
  cv::erode(ref.crop, inner, cv::getStructuringElement(cv::MORPH_RECT, {7, 7}));  // 3 cells each way
  Scorable s;
  for (size_t i = 0; i < ref.vertex_cells.size(); ++i) {
    if (!inner(ref.vertex_cells[i])) continue;
    cv::Point2d px;
    cv::Vec2d m;
    if (!PixelOfCell(ref, truth0.truth.truth.points_mm, ref.vertex_cells[i], &px) ||
        !MaterialAt(truth0.truth.surface_xy, px, &m) || !MaterialOfCell(ref, head, truth0, ref.vertex_cells[i], &m))
      continue;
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
    const Eigen::Vector3d placed = reg.frame_from_reference.rotation * shape + reg.frame_from_reference.translation;
    const Eigen::Vector3d truth_point = CamFromHead(truth, head.SkinToHead(s.material[j], truth.pose.head));
    e.errors_mm.push_back((placed - truth_point).norm());
  }
  return e;
}

struct RunScore {
  std::vector<double> all, open, blink;
  double worst_rotation_deg = 0, worst_translation_mm = 0;
  int frames = 0, failed = 0;
  StepTimes mean;
};

// Registers 3D frames first..last of `rig` to `ref` (from frame 0 of
// `ref_rig`), scoring each against the truth.
RunScore RegisterAndScore(VirtualRig& ref_rig, const sim::GroupTruth& t0, const ReferenceFace& ref,
                          VirtualRig& rig, int first, int last, const RegistrationOptions& options, bool same_session) {
  RunScore out;
  const Scorable scorable = ScorableVertices(ref, ref_rig.sim().head(), t0);
  EXPECT_GT(scorable.index.size(), ref.vertex_cells.size() / 2);
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& p : ref.marker_points) centre += p;
  centre /= static_cast<double>(ref.marker_points.size());
  std::unique_ptr<Registrar> registrar;
  if (same_session) registrar = std::make_unique<Registrar>(ref, options, ReferenceMarkers(ref));
  FrameRegistration reg;
  for (int g = first; g <= last; ++g) {
    DepthField d;
    sim::GroupTruth t;
    rig.Reconstruct(static_cast<uint64_t>(g), &d, &t);
    if (!registrar) {
      auto start = AcquireMarkers(ref, d, options);
      EXPECT_TRUE(start) << start.message();
      if (!start) return out;
      registrar = std::make_unique<Registrar>(ref, options, std::move(*start));
    }
    const Status s = registrar->Register(d, &reg);
    EXPECT_TRUE(s) << "3D frame " << g << ": " << s.message();
    if (!s) {
      ++out.failed;
      continue;
    }
    ++out.frames;
    const RigidPose truth = TruePose(t0, t);
    out.worst_rotation_deg = std::max(out.worst_rotation_deg, RotationAngleDeg(truth.rotation, reg.frame_from_reference.rotation));
    out.worst_translation_mm =
        std::max(out.worst_translation_mm, ((reg.frame_from_reference.rotation * centre + reg.frame_from_reference.translation) -
                                            (truth.rotation * centre + truth.translation)).norm());
    const Evaluated e = Score(scorable, rig.sim().head(), t, reg);
    // A vertex whose cell plus flow lands on no surface (a shadow's edge
    // moves with the head) is reported unplaced, not guessed: measured
    // 95.7-99% placed per frame.
    EXPECT_GE(e.placed, 0.94 * e.vertices) << "frame " << g;
    const double aperture = rig.sim().head().Mouth(t.pose.head).aperture_mm();
    out.all.insert(out.all.end(), e.errors_mm.begin(), e.errors_mm.end());
    if (aperture > 8) out.open.insert(out.open.end(), e.errors_mm.begin(), e.errors_mm.end());
    if (t.pose.head.blink > 0.3) out.blink.insert(out.blink.end(), e.errors_mm.begin(), e.errors_mm.end());
    const StepTimes& st = reg.times;
    out.mean = {out.mean.track_ms + st.track_ms, out.mean.rigid_ms + st.rigid_ms,
                out.mean.preprocess_ms + st.preprocess_ms, out.mean.map_ms + st.map_ms,
                out.mean.flow_ms + st.flow_ms, out.mean.sample_ms + st.sample_ms};
  }
  const double n = std::max(1, out.frames);
  out.mean = {out.mean.track_ms / n, out.mean.rigid_ms / n, out.mean.preprocess_ms / n, out.mean.map_ms / n,
              out.mean.flow_ms / n, out.mean.sample_ms / n};
  std::printf("pose over %d frames: worst rotation error %.3f deg, worst translation error %.3f mm\n", out.frames,
              out.worst_rotation_deg, out.worst_translation_mm);
  std::printf("correspondence: median %.3f p95 %.3f mm (%zu); mouth open > 8 mm: median %.3f p95 %.3f (%zu); "
              "blinking: median %.3f p95 %.3f (%zu)\n",
              Percentile(out.all, 0.5), Percentile(out.all, 0.95), out.all.size(), Percentile(out.open, 0.5),
              Percentile(out.open, 0.95), out.open.size(), Percentile(out.blink, 0.5), Percentile(out.blink, 0.95),
              out.blink.size());
  std::printf("mean ms per frame: track %.2f rigid %.2f preprocess %.2f map %.2f flow %.2f sample %.2f\n",
              out.mean.track_ms, out.mean.rigid_ms, out.mean.preprocess_ms, out.mean.map_ms, out.mean.flow_ms,
              out.mean.sample_ms);
  return out;
}

// The required bounds: rotation 0.2 degrees, translation 0.3 mm,
// median 0.5 mm and 95th percentile 1.5 mm over all frames, while blinking
// and with the mouth open past 8 mm. Measured over the six sessions here:
// 0.11-0.15 degrees, 0.10-0.11 mm; medians 0.18-0.19 mm; 95th percentiles
// 0.71-0.75 mm over all frames, 0.69-0.77 while blinking and 1.32-1.49
// with the mouth open (the jaw's drop, where the chin's markers are few,
// is the hardest: registration.h, RegistrationOptions::follow).
void ExpectBounds(const RunScore& r) {
  EXPECT_EQ(r.failed, 0);
  EXPECT_LE(r.worst_rotation_deg, 0.2);
  EXPECT_LE(r.worst_translation_mm, 0.3);
  EXPECT_LE(Percentile(r.all, 0.5), 0.5);
  EXPECT_LE(Percentile(r.all, 0.95), 1.5);
  if (!r.open.empty()) {
    EXPECT_LE(Percentile(r.open, 0.5), 0.5);
    EXPECT_LE(Percentile(r.open, 0.95), 1.5);
  }
  if (!r.blink.empty()) {
    EXPECT_LE(Percentile(r.blink, 0.5), 0.5);
    EXPECT_LE(Percentile(r.blink, 0.95), 1.5);
  }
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
  // 2.2 s: the blink at 0.6 s, "aa" at 1.24 s and "ae" at 2.0 s.
  const RunScore r = RegisterAndScore(rig, t0, *ref, rig, 1, 88, options, true);
  ASSERT_FALSE(r.open.empty()) << "the sentence should open the mouth past 8 mm";
  ASSERT_FALSE(r.blink.empty()) << "the head should blink at 0.6 s";
  ExpectBounds(r);
}

// Other sessions: the head rests elsewhere, sways on its own (its own
// seed) and says the sentence again; its markers are found by their
// constellation, and its frames registered to the first session's
// reference. The first rests 12 mm to the side, 8 mm higher and 15 mm
// further back; the others 9 mm to the other side, 6 mm lower and 8 mm
// nearer, each with its own sway, blink and speech timing.
struct Placement {
  cv::Vec3d rest_mm;
  uint64_t seed;
};

class RegistrationSessions : public ::testing::TestWithParam<Placement> {};

TEST_P(RegistrationSessions, TheHeadElsewhere) {
  VirtualRig a(true, sim::HeadMotionOptions(), 11);
  sim::HeadMotionOptions placed;
  placed.rest_translation_mm = GetParam().rest_mm;
  VirtualRig b(true, placed, GetParam().seed);
  ASSERT_TRUE(a.ok() && b.ok());
  const RegistrationOptions options;
  DepthField d0;
  sim::GroupTruth t0;
  a.Reconstruct(0, &d0, &t0);
  auto ref = MakeReference(d0, a.sim().calibration().camera_matrix, options);
  ASSERT_TRUE(ref) << ref.message();
  // 2.2 s of b from its start, as above.
  const RunScore r = RegisterAndScore(a, t0, *ref, b, 0, 88, options, false);
  EXPECT_EQ(r.frames, 89);
  ASSERT_FALSE(r.open.empty()) << "the sentence should open the mouth past 8 mm";
  ExpectBounds(r);
}

INSTANTIATE_TEST_SUITE_P(Placements, RegistrationSessions,
                         ::testing::Values(Placement{{12, -8, 535}, 23}, Placement{{-9, 6, 512}, 37},
                                           Placement{{-9, 6, 512}, 51}, Placement{{-9, 6, 512}, 63},
                                           Placement{{-9, 6, 512}, 79}),
                         [](const ::testing::TestParamInfo<Placement>& info) {
                           return "seed" + std::to_string(info.param.seed);
                         });

TEST(Registration, BadInput) {
  RegistrationOptions options;
  DepthField blank;
  blank.points_mm = cv::Mat3f(480, 640, cv::Vec3f(0, 0, 500));
  blank.texture = cv::Mat1b(480, 640, uint8_t{120});
  blank.valid = cv::Mat1b(480, 640, uint8_t{255});
  auto ref = MakeReference(blank, cv::Matx33d(900, 0, 320, 0, 900, 240, 0, 0, 1), options);
  ASSERT_FALSE(ref);
  EXPECT_NE(ref.message().find("markers"), std::string::npos) << ref.message();
  options.vertex_step = 0;
  ref = MakeReference(blank, cv::Matx33d::eye(), options);
  ASSERT_FALSE(ref);
  EXPECT_NE(ref.message().find("vertex_step"), std::string::npos) << ref.message();
}

}  // namespace
}  // namespace articula::reg
