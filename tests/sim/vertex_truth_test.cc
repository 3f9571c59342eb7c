// The vertices' true positions (sim::VertexTruth) against the rig's
// rendered truth: vertices taken from the first 3D frame of the speaking
// head are given material points there and carried to later instants (the
// blink closed, the mouth widest on "aa" and on "ae", the head moved
// furthest), where they must lie on that instant's rendered surface, at the
// pixels whose material coordinates are theirs.
//
// Bounds, from how the truth is rendered (head_height_map.h,
// head_renderer.h): the rendered surface is the head model sampled every
// h = 0.5 mm in head x, y and interpolated bilinearly, each camera ray's hit
// settled to 5 micrometres, and each pixel takes the material coordinates of
// the height-map sample nearest its hit. The model (SkinToHead) is exact.
// - Distance to the surface (across it, from the truth's four pixels around
//   the vertex's projection): the map's chord error h^2 k / 8 is 0.017 mm at
//   the nose ridge's curvature k ~ 0.55 / mm and micrometres on most of the
//   face; interpolating between pixels 0.43 mm apart adds about as much:
//   under 0.03 mm away from the truth's artefacts (NearArtefact), where it
//   is up to 0.7 mm (a crease cut by the map: the nose tip's slope jumps by
//   4.6, h * 4.6 / 4 = 0.6 mm). Those are a few percent of the face: median
//   under 0.01 mm, 99th percentile under 0.05 mm over all.
// - Material coordinates: a pixel's are those of a sample within half the
//   grid's diagonal of its hit, 0.354 mm in head x, y, so the four pixels'
//   interpolated are within that of where the vertex lands; compared where
//   both land (SkinToHead of each at that instant), whatever the skin's
//   stretch, under 0.354 + 0.01 mm away from the artefacts. As material
//   coordinates the error is ~0.18 mm typical: median under 0.3 mm.
// - Seen: facing the camera (within 60 degrees) and away from the
//   artefacts, the four pixels are one patch of skin (fewer than 0.1% not).
// Measured (two tests, 4 instants each): to the surface median 0.0016-0.0017
// mm, 99th percentile 0.011-0.023 mm, at most 0.019 mm off the artefacts;
// material median 0.17 mm, landing at most 0.341 mm off the artefacts.
#include "pipeline/sim/vertex_truth.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "pipeline/register/registration.h"
#include "pipeline/sim/rig_simulator.h"
#include "tests/support/harvard_phones.h"
#include "tests/support/virtual_rig.h"

namespace articula::sim {
namespace {

using ::articula::testing::HarvardOnePhones;

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())))];
}

bool Finite(const cv::Vec2f& v) { return std::isfinite(v[0]) && std::isfinite(v[1]); }

// Later instants of the utterance that stress the correspondence: the
// blink closed furthest, the widest mouth on "aa" (1.24 s) and on "ae"
// (2.0 s), and the head moved furthest from the reference.
std::vector<uint64_t> StressGroups(RigSimulator& sim, const HeadScript& script, uint64_t reference) {
  const auto pose = [&](uint64_t g) { return script.At(static_cast<double>(sim.GroupTimeNs(g)) * 1e-9); };
  const ScenePose p0 = pose(reference);
  uint64_t blink = 0, aa = 0, ae = 0, moved = 0;
  double best_blink = -1, best_aa = -1, best_ae = -1, best_moved = -1;
  for (uint64_t g = reference + 1; static_cast<double>(sim.GroupTimeNs(g)) * 1e-9 < script.speech()->duration_s(); ++g) {
    const ScenePose p = pose(g);
    const double t = static_cast<double>(sim.GroupTimeNs(g)) * 1e-9;
    const double aperture = sim.head().Mouth(p.head).aperture_mm();
    if (p.head.blink > best_blink) best_blink = p.head.blink, blink = g;
    if (t < 1.6 && aperture > best_aa) best_aa = aperture, aa = g;
    if (t > 1.8 && aperture > best_ae) best_ae = aperture, ae = g;
    // Where the pose puts a point at the face's centre.
    const cv::Vec3d centre(0, 0, 40);
    const double moved_mm = cv::norm((p.cam_from_head_rotation * centre + p.cam_from_head_translation_mm) -
                                     (p0.cam_from_head_rotation * centre + p0.cam_from_head_translation_mm));
    if (moved_mm > best_moved) best_moved = moved_mm, moved = g;
  }
  std::vector<uint64_t> groups = {blink, aa, ae, moved};
  std::sort(groups.begin(), groups.end());
  groups.erase(std::unique(groups.begin(), groups.end()), groups.end());
  return groups;
}

// The model's unit normal at a material point, camera frame.
cv::Vec3d Normal(const HeadModel& head, const ScenePose& pose, const cv::Vec2d& m) {
  const cv::Vec3d o = head.SkinToHead(m, pose.head);
  const cv::Vec3d dx = head.SkinToHead(m + cv::Vec2d(1e-3, 0), pose.head) - o;
  const cv::Vec3d dy = head.SkinToHead(m + cv::Vec2d(0, 1e-3), pose.head) - o;
  return cv::normalize(pose.cam_from_head_rotation * dx.cross(dy));
}

// Where the rendered truth departs from the model, so that the tight
// bounds above do not hold there (reported, bounded only by percentiles):
// - the nose tip's crease: the ridge's slope jumps at y = 15 (|x| under ~2
//   sigma of its 11 mm width), and the bilinear height map cuts across it;
// - the lips' margins while the mouth is open (material y within two
//   samples of the mouth line, y = 50, |x| < 25 + 1): a height-map sample in the
//   gap between the lips is the mouth's interior, 4-5 mm deeper, and the
//   bilinear map ramps down to it; towards the corners the gap is narrower
//   than a sample and no pixel shows the interior;
// - within 3 pixels of a pixel of another surface (an eye's bulge, the
//   mouth's interior; the wall, beyond the face's outline, where the face
//   turns away from the camera and the map's chord error grows with its
//   curvature): the ramp spans a sample (1.2 pixels) and a vertex's patch
//   one more.
bool NearArtefact(const HeadModel& head, const GroupTruth& t, int x, int y, const cv::Vec2d& m) {
  if (std::abs(m[1] - 15) < 0.75 && std::abs(m[0]) < 25) return true;
  if (head.Mouth(t.pose.head).aperture_mm() > 0 && std::abs(m[1] - HeadModel::kMouthY) < 1 &&
      std::abs(m[0]) < HeadModel::kNeutralMouthWidth / 2 + 1)
    return true;
  const cv::Mat1b& material = t.truth.material;
  for (int r = std::max(y - 3, 0); r <= std::min(y + 3, material.rows - 1); ++r)
    for (int c = std::max(x - 3, 0); c <= std::min(x + 3, material.cols - 1); ++c) {
      const auto kind = static_cast<Material>(material(r, c));
      if (kind != Material::kSkin && kind != Material::kLip && kind != Material::kMarker) return true;
    }
  return false;
}

struct Agreement {
  // Per vertex compared: its distance to the truth's surface patch across
  // the patch (along the camera ray it grows as 1 / cos of the incidence,
  // ~7x at the face's outline) and along the ray; |truth material - its
  // material|, and the same where the two land at that instant (head x, y);
  // whether it is near a truth artefact.
  std::vector<double> surface_mm, along_mm, material_mm, landing_mm;
  std::vector<bool> artefact;
  int seen = 0, off_patch = 0, off_patch_facing = 0, hidden = 0;
  void Append(const Agreement& o) {
    surface_mm.insert(surface_mm.end(), o.surface_mm.begin(), o.surface_mm.end());
    along_mm.insert(along_mm.end(), o.along_mm.begin(), o.along_mm.end());
    material_mm.insert(material_mm.end(), o.material_mm.begin(), o.material_mm.end());
    landing_mm.insert(landing_mm.end(), o.landing_mm.begin(), o.landing_mm.end());
    artefact.insert(artefact.end(), o.artefact.begin(), o.artefact.end());
    seen += o.seen;
    off_patch += o.off_patch;
    off_patch_facing += o.off_patch_facing;
    hidden += o.hidden;
  }
  std::vector<double> Clean(const std::vector<double>& v) const {
    std::vector<double> out;
    for (size_t i = 0; i < v.size(); ++i)
      if (!artefact[i]) out.push_back(v[i]);
    return out;
  }
  void Print(const char* what) const {
    const std::vector<double> clean_surface = Clean(surface_mm), clean_landing = Clean(landing_mm);
    std::printf("%s: %d seen, %d hidden by the model, %d at an edge of the truth (%d facing the camera off its "
                "artefacts), %zu near its artefacts\n  to the surface: median %.4f p99 %.4f max %.3f mm, max %.4f "
                "off the artefacts; along the ray median %.4f p99 %.4f mm\n  material: median %.3f p99 %.3f max %.3f "
                "mm; landing median %.3f max %.3f mm, max %.3f off the artefacts\n",
                what, seen, hidden, off_patch, off_patch_facing, surface_mm.size() - clean_surface.size(),
                Percentile(surface_mm, 0.5), Percentile(surface_mm, 0.99), Percentile(surface_mm, 1.0),
                Percentile(clean_surface, 1.0), Percentile(along_mm, 0.5), Percentile(along_mm, 0.99),
                Percentile(material_mm, 0.5), Percentile(material_mm, 0.99), Percentile(material_mm, 1.0),
                Percentile(landing_mm, 0.5), Percentile(landing_mm, 1.0), Percentile(clean_landing, 1.0));
  }
};

// The vertices' predicted camera-frame positions at instant `t` against its
// rendered truth. A vertex counts where the model shows its material point
// at that instant (not under an eye, not in the mouth: else hidden) and the
// truth's four pixels around its projection are one patch of skin (their
// material coordinates agree within 3 mm; else off_patch: an occluding
// edge, the open mouth's margin, or a flank so oblique that a pixel spans
// more than that of skin).
void Compare(const HeadModel& head, const cv::Matx33d& k, const GroupTruth& t, const VertexTruth& vt,
             const std::vector<cv::Vec3f>& predicted, Agreement* a) {
  const cv::Mat3f& points = t.truth.truth.points_mm;
  const cv::Mat2f& xy = t.truth.surface_xy;
  for (size_t i = 0; i < predicted.size(); ++i) {
    const cv::Vec2d m = vt.material()[i];
    if (!std::isfinite(m[0])) continue;
    const cv::Vec3d h = head.SkinToHead(m, t.pose.head);
    const SurfacePoint s = head.At(h[0], h[1], t.pose.head);
    if (!(s.hit && (s.material == Material::kSkin || s.material == Material::kLip || s.material == Material::kMarker) &&
          cv::norm(s.material_xy - m) < 0.01)) {
      ++a->hidden;
      continue;
    }
    const cv::Vec3d q(predicted[i]);
    const double u = k(0, 0) * q[0] / q[2] + k(0, 2), v = k(1, 1) * q[1] / q[2] + k(1, 2);
    const int c0 = static_cast<int>(std::floor(u)), r0 = static_cast<int>(std::floor(v));
    if (c0 < 0 || r0 < 0 || c0 + 1 >= points.cols || r0 + 1 >= points.rows) continue;
    ++a->seen;
    const double fu = u - c0, fv = v - r0;
    cv::Vec3d p(0, 0, 0), corner[2][2];
    cv::Vec2d mt(0, 0);
    bool skin = true;
    for (int j = 0; j < 2; ++j)
      for (int i2 = 0; i2 < 2; ++i2) {
        const double w = (i2 ? fu : 1 - fu) * (j ? fv : 1 - fv);
        corner[j][i2] = cv::Vec3d(points(r0 + j, c0 + i2));
        const cv::Vec2f x = xy(r0 + j, c0 + i2);
        skin = skin && Finite(x) && cv::norm(x - xy(r0, c0)) < 3;
        p += w * corner[j][i2];
        mt += w * cv::Vec2d(x[0], x[1]);
      }
    if (!skin) {
      ++a->off_patch;
      // Facing the camera (within 60 degrees a pixel spans under 0.9 mm)
      // and away from the artefacts, the patch should be one.
      if (std::abs(Normal(head, t.pose, m).dot(cv::normalize(q))) > 0.5 &&
          !NearArtefact(head, t, static_cast<int>(std::lround(u)), static_cast<int>(std::lround(v)), m)) {
        ++a->off_patch_facing;
      }
      continue;
    }
    const cv::Vec3d normal = cv::normalize((corner[1][1] - corner[0][0]).cross(corner[0][1] - corner[1][0]));
    a->surface_mm.push_back(std::abs((q - p).dot(normal)));
    a->along_mm.push_back(std::abs(cv::norm(q) - p.dot(q / cv::norm(q))));
    a->material_mm.push_back(cv::norm(mt - m));
    const cv::Vec3d ht = head.SkinToHead(mt, t.pose.head);
    a->landing_mm.push_back(std::hypot(ht[0] - h[0], ht[1] - h[1]));
    a->artefact.push_back(NearArtefact(head, t, static_cast<int>(std::lround(u)), static_cast<int>(std::lround(v)), m));
  }
}

struct Report {
  Agreement all;
  double line_max_mm = 0;        // At() at the reference pose against the vertex less its offset
  std::vector<double> across_mm; // per vertex, its offset across the surface (NaN where unknown)
};

// Builds the vertices' truth on group `reference` and compares them there
// (self-consistency against the vertices) and at the stress groups.
Report Check(RigSimulator& sim, const HeadScript& script, uint64_t reference, const GroupTruth& t0,
             const std::vector<cv::Vec3f>& vertices, const std::vector<cv::Vec3f>& directions,
             Expected<VertexTruth>* out) {
  Report r;
  const cv::Matx33d k = sim.calibration().camera_matrix;
  *out = VertexTruth::Create(sim.head(), ReferenceFrameTruth::FromGroup(t0, k), vertices, directions);
  EXPECT_TRUE(*out) << out->message();
  if (!*out) return r;
  const VertexTruth& vt = **out;
  std::printf("%s\n", vt.summary().Describe().c_str());
  std::vector<cv::Vec3f> at;
  vt.At(sim.head(), t0.pose.head, &at);
  r.across_mm.assign(at.size(), NAN);
  for (size_t i = 0; i < at.size(); ++i) {
    if (!std::isfinite(at[i][0])) continue;
    // The vertex less its offset along its line is the model's point.
    const cv::Vec3d d = directions.empty() ? cv::normalize(cv::Vec3d(vertices[i])) : cv::normalize(cv::Vec3d(directions[i]));
    const double offset = vt.offset_mm()[i];
    const cv::Vec3d expected = cv::Vec3d(vertices[i]) - offset * d;
    r.line_max_mm = std::max(r.line_max_mm, cv::norm(cv::Vec3d(at[i]) - expected));
    r.across_mm[i] = std::abs(offset * d.dot(Normal(sim.head(), t0.pose, vt.material()[i])));
  }
  std::printf("at the reference pose: on the vertices' lines to %.2g mm\n", r.line_max_mm);
  for (uint64_t g : StressGroups(sim, script, reference)) {
    GroupTruth t;
    sim.RenderTruth(g, &t);
    std::vector<cv::Vec3f> cam, ref_frame;
    vt.AtCamera(sim.head(), t.pose, &cam);
    // At() in the reference head frame carried to this instant's camera is the same.
    vt.At(sim.head(), t.pose.head, &ref_frame);
    const cv::Matx33d rel = t.pose.cam_from_head_rotation * t0.pose.cam_from_head_rotation.t();
    double worst = 0;
    for (size_t i = 0; i < cam.size(); ++i)
      if (std::isfinite(cam[i][0]))
        worst = std::max(worst, cv::norm(rel * (cv::Vec3d(ref_frame[i]) - t0.pose.cam_from_head_translation_mm) +
                                         t.pose.cam_from_head_translation_mm - cv::Vec3d(cam[i])));
    EXPECT_LT(worst, 1e-3) << "group " << g;
    Agreement a;
    Compare(sim.head(), k, t, vt, cam, &a);
    const cv::Vec3d centre(0, 0, 40);
    const double moved_mm = cv::norm((t.pose.cam_from_head_rotation * centre + t.pose.cam_from_head_translation_mm) -
                                     (t0.pose.cam_from_head_rotation * centre + t0.pose.cam_from_head_translation_mm));
    char what[128];
    std::snprintf(what, sizeof what, "group %llu (aperture %.1f mm, blink %.2f, head moved %.2f mm)",
                  static_cast<unsigned long long>(g), sim.head().Mouth(t.pose.head).aperture_mm(), t.pose.head.blink,
                  moved_mm);
    a.Print(what);
    r.all.Append(a);
  }
  return r;
}

// The bounds of the file's comment, over the stress groups together.
void ExpectAgreement(const Report& r) {
  const Agreement& a = r.all;
  ASSERT_GT(a.seen, 0);
  a.Print("over the groups");
  EXPECT_LT(Percentile(a.surface_mm, 0.5), 0.01);
  EXPECT_LT(Percentile(a.surface_mm, 0.99), 0.05);
  EXPECT_LT(Percentile(a.Clean(a.surface_mm), 1.0), 0.03);
  EXPECT_LT(Percentile(a.material_mm, 0.5), 0.3);
  EXPECT_LT(Percentile(a.Clean(a.landing_mm), 1.0), 0.364);
  EXPECT_LT(a.off_patch_facing, 0.001 * a.seen);
  EXPECT_EQ(a.hidden, 0);
}

HeadScript SpeakingHead() {
  return HeadScript(speech::Coarticulation(HarvardOnePhones(), speech::CoarticulationOptions()), HeadMotionOptions(), 3);
}

// The truth's own points as vertices: every 4th pixel of the skin and lips.
// They lie on the rendered surface, so at the reference pose the model puts
// them back within the map's chord error across the surface (99th
// percentile under 0.02 mm, at most 0.03 mm off the artefacts; along the
// camera ray it is 1 / cos of the incidence more, ~7x at the outline), and
// exactly on their rays (to the vertices' float rounding, 3e-5 mm).
// Measured: across median 0.0011, p99 0.0056, max 0.010 mm off the
// artefacts; 5316 of 5324 known (4 on an eye's rim and 4 on the lower lip's
// margin, where the model's ray meets the eye or the mouth's interior).
TEST(VertexTruth, TruthPixelsFollowTheHead) {
  const HeadScript script = SpeakingHead();
  auto sim = RigSimulator::Create(RigSimulatorOptions(), &script);
  ASSERT_TRUE(sim) << sim.message();
  GroupTruth t0;
  (*sim)->RenderTruth(0, &t0);
  std::vector<cv::Vec3f> vertices;
  std::vector<cv::Point> pixels;
  for (int y = 0; y < t0.truth.surface_xy.rows; y += 4)
    for (int x = 0; x < t0.truth.surface_xy.cols; x += 4)
      if (Finite(t0.truth.surface_xy(y, x))) {
        vertices.push_back(t0.truth.truth.points_mm(y, x));
        pixels.emplace_back(x, y);
      }
  Expected<VertexTruth> vt = Status::Error("not made");
  const Report r = Check(**sim, script, 0, t0, vertices, {}, &vt);
  ASSERT_TRUE(vt);
  EXPECT_GE(vt->known(), 0.995 * static_cast<double>(vertices.size())) << vt->summary().Describe();
  std::vector<double> along, across, across_clean;
  for (size_t i = 0; i < vertices.size(); ++i) {
    if (!std::isfinite(r.across_mm[i])) continue;
    along.push_back(std::abs(vt->offset_mm()[i]));
    across.push_back(r.across_mm[i]);
    if (!NearArtefact((*sim)->head(), t0, pixels[i].x, pixels[i].y, vt->material()[i]))
      across_clean.push_back(r.across_mm[i]);
  }
  std::printf("vertices from the model's points: along the rays median %.2g p99 %.2g max %.2g mm; across the surface "
              "median %.2g p99 %.2g max %.2g mm, max %.2g off the truth's artefacts\n",
              Percentile(along, 0.5), Percentile(along, 0.99), Percentile(along, 1.0), Percentile(across, 0.5),
              Percentile(across, 0.99), Percentile(across, 1.0), Percentile(across_clean, 1.0));
  EXPECT_LT(Percentile(across, 0.99), 0.02);
  EXPECT_LT(Percentile(across_clean, 1.0), 0.03);
  EXPECT_LT(r.line_max_mm, 1e-3);
  ExpectAgreement(r);
}

// The registration reference's own vertices (reg::MakeReference on the
// reconstructed first 3D frame), each on its cell's radial ray (the
// definition tests/register/registration_test.cc scores by). They are off
// the true surface by the reconstruction's error, so their offsets are that
// error: the rig is designed for under 0.45 mm RMS (rig_simulator_test.cc),
// a median |offset| under 0.674 of it, 0.3 mm (measured 0.10 mm). Their
// material points then follow the head like the truth's own. The unknown
// (measured 3%) are on the eyes (486), on the eyes' rims and the lips'
// margins, or filled in by the reference's preprocessing.
TEST(VertexTruth, RegistrationReferenceFollowsTheHead) {
  const HeadScript script = SpeakingHead();
  testing::VirtualRig rig(&script, RigSimulatorOptions());
  ASSERT_TRUE(rig.ok());
  DepthField d0;
  GroupTruth t0;
  rig.Reconstruct(0, &d0, &t0);
  auto ref = reg::MakeReference(d0, rig.sim().calibration().camera_matrix, reg::RegistrationOptions());
  ASSERT_TRUE(ref) << ref.message();
  std::vector<cv::Vec3f> vertices, directions;
  for (const Eigen::Vector3f& p : ref->mesh.vertices_mm) {
    vertices.emplace_back(p.x(), p.y(), p.z());
    directions.emplace_back(static_cast<float>(p.x() - ref->grid.axis_x_mm), 0.0f,
                            static_cast<float>(p.z() - ref->grid.axis_z_mm));
  }
  Expected<VertexTruth> vt = Status::Error("not made");
  const Report r = Check(rig.sim(), script, 0, t0, vertices, directions, &vt);
  ASSERT_TRUE(vt);
  EXPECT_GE(vt->known(), 0.95 * static_cast<double>(vertices.size())) << vt->summary().Describe();
  std::vector<double> offsets;
  for (float o : vt->offset_mm())
    if (std::isfinite(o)) offsets.push_back(std::abs(o));
  std::printf("offsets: median %.3f p95 %.3f p99 %.3f mm\n", Percentile(offsets, 0.5), Percentile(offsets, 0.95),
              Percentile(offsets, 0.99));
  EXPECT_LT(Percentile(offsets, 0.5), 0.3);
  EXPECT_LT(r.line_max_mm, 1e-3);
  ExpectAgreement(r);
}

TEST(VertexTruth, RefusesMismatchedInput) {
  const HeadScript script = SpeakingHead();
  auto sim = RigSimulator::Create(RigSimulatorOptions(), &script);
  ASSERT_TRUE(sim) << sim.message();
  GroupTruth t0;
  (*sim)->RenderTruth(0, &t0);
  const cv::Matx33d k = (*sim)->calibration().camera_matrix;
  std::vector<cv::Vec3f> vertices;
  for (int y = 0; y < t0.truth.surface_xy.rows; y += 8)
    for (int x = 0; x < t0.truth.surface_xy.cols; x += 8)
      if (Finite(t0.truth.surface_xy(y, x))) vertices.push_back(t0.truth.truth.points_mm(y, x));
  ReferenceFrameTruth ref = ReferenceFrameTruth::FromGroup(t0, k);
  // Another instant's pose (the head 1.5 s later) with this truth.
  ReferenceFrameTruth moved = ref;
  moved.pose = script.At(1.5);
  auto r = VertexTruth::Create((*sim)->head(), moved, vertices);
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("reference pose does not match"), std::string::npos) << r.message();
  ReferenceFrameTruth wrong = ref;
  wrong.surface_xy = cv::Mat1f(480, 640, 0.0f);
  r = VertexTruth::Create((*sim)->head(), wrong, vertices);
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("surface_xy"), std::string::npos) << r.message();
  r = VertexTruth::Create((*sim)->head(), ref, vertices, std::vector<cv::Vec3f>(3, cv::Vec3f(0, 0, 1)));
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("directions"), std::string::npos) << r.message();
  VertexTruthOptions bad;
  bad.max_offset_mm = 0;
  r = VertexTruth::Create((*sim)->head(), ref, vertices, {}, bad);
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("max_offset_mm"), std::string::npos) << r.message();
  // Vertices off the face (the wall) name no material point.
  r = VertexTruth::Create((*sim)->head(), ref, {cv::Vec3f(-300, 0, 680), cv::Vec3f(0, 0, -5)});
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("no vertex"), std::string::npos) << r.message();
}

}  // namespace
}  // namespace articula::sim
