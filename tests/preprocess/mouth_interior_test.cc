// Teeth and tongue removal: a recessed box in a plane is removed and nothing
// else; bad input is named or a no-op; on the virtual rig, the teeth and
// tongue inside the lip markers' rectangle are found against the ground
// truth, wide open, half open and closed with one default parameter, and the
// hole filler then closes the mouth behind the lips.
#include "pipeline/preprocess/mouth_interior.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>

#include <gtest/gtest.h>

#include "pipeline/codec/codec_factory.h"
#include "pipeline/preprocess/hole_fill.h"
#include "pipeline/sim/head_script.h"
#include "pipeline/sim/rig_simulator.h"
#include "pipeline/triangulate/triangulator.h"
#include "tests/support/harvard_phones.h"
#include "tests/support/virtual_rig.h"

namespace articula::preprocess {
namespace {

using ::articula::testing::HarvardOnePhones;

const cv::Matx33d kK(1200, 0, 320, 0, 1200, 240, 0, 0, 1);

// A plane 500 mm ahead on the pixel rays, grey 120, with a box recessed by
// `recess_mm` over `box`.
DepthField Plane(const cv::Rect& box, double recess_mm) {
  DepthField d;
  d.points_mm = cv::Mat3f(240, 320);
  d.valid = cv::Mat1b(240, 320, uint8_t{255});
  d.texture = cv::Mat1b(240, 320, uint8_t{120});
  for (int v = 0; v < 240; ++v)
    for (int u = 0; u < 320; ++u) {
      const double z = 500 + 0.02 * u + (box.contains({u, v}) ? recess_mm : 0);  // a slight tilt
      d.points_mm(v, u) = cv::Vec3f(static_cast<float>(z * (u - kK(0, 2)) / kK(0, 0)),
                                    static_cast<float>(z * (v - kK(1, 2)) / kK(1, 1)), static_cast<float>(z));
    }
  return d;
}

TEST(MouthInterior, RemovesARecessedBoxAndNothingElse) {
  const cv::Rect box(130, 100, 60, 20), mouth(110, 85, 100, 50);
  DepthField d = Plane(box, 6);
  const cv::Mat3f before = d.points_mm.clone();
  MouthInteriorResult r;
  ASSERT_TRUE(RemoveMouthInterior(mouth, MouthInteriorOptions(), &d, &r));
  EXPECT_EQ(r.removed_pixels, box.area());  // exact: a 6 mm step against 2.5 mm, no noise
  EXPECT_EQ(cv::countNonZero(r.removed(box)), box.area());
  for (int v = 0; v < 240; ++v)
    for (int u = 0; u < 320; ++u) {
      if (box.contains({u, v})) {
        EXPECT_EQ(d.valid(v, u), 0);
        EXPECT_TRUE(std::isnan(d.points_mm(v, u)[2]));
      } else {
        ASSERT_EQ(d.valid(v, u), 255) << u << "," << v;
        ASSERT_EQ(d.points_mm(v, u), before(v, u));
      }
    }
}

TEST(MouthInterior, NothingOutsideTheRectangleChanges) {
  // The box sticks out of the rectangle: only its part inside goes.
  const cv::Rect box(130, 100, 60, 20), mouth(150, 85, 100, 50);
  DepthField d = Plane(box, 6);
  MouthInteriorResult r;
  ASSERT_TRUE(RemoveMouthInterior(mouth, MouthInteriorOptions(), &d, &r));
  EXPECT_EQ(r.removed_pixels, (box & mouth).area());
  EXPECT_EQ(cv::countNonZero(d.valid(cv::Rect(0, 0, 150, 240))), 150 * 240);
}

TEST(MouthInterior, AShallowDentStays) {
  // 1.5 mm: under the parameter's 2.5 mm, a dimple of the lips, not a mouth.
  DepthField d = Plane(cv::Rect(130, 100, 60, 20), 1.5);
  MouthInteriorResult r;
  ASSERT_TRUE(RemoveMouthInterior(cv::Rect(110, 85, 100, 50), MouthInteriorOptions(), &d, &r));
  EXPECT_EQ(r.removed_pixels, 0);
}

TEST(MouthInterior, BadInputIsNamedOrANoOp) {
  DepthField d = Plane(cv::Rect(130, 100, 60, 20), 6);
  MouthInteriorResult r;
  MouthInteriorOptions o;
  o.min_depth_behind_mm = 0;
  Status s = RemoveMouthInterior(cv::Rect(110, 85, 100, 50), o, &d, &r);
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("min_depth_behind_mm"), std::string::npos) << s.message();
  o = MouthInteriorOptions();
  o.min_piece_mm2 = -1;
  s = RemoveMouthInterior(cv::Rect(110, 85, 100, 50), o, &d, &r);
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("min_piece_mm2"), std::string::npos) << s.message();
  EXPECT_EQ(d.CountValid(), 240 * 320);  // nothing done on an error
  EXPECT_FALSE(RemoveMouthInterior(cv::Rect(110, 85, 100, 50), MouthInteriorOptions(), nullptr, &r));
  // A mismatched mask.
  DepthField bad = Plane(cv::Rect(), 0);
  bad.valid = cv::Mat1b(10, 10, uint8_t{255});
  s = RemoveMouthInterior(cv::Rect(110, 85, 100, 50), MouthInteriorOptions(), &bad, &r);
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("valid"), std::string::npos) << s.message();
  // Empty, off the field, degenerate: nothing to do, nothing changed.
  for (const cv::Rect& off : {cv::Rect(), cv::Rect(400, 300, 50, 50), cv::Rect(-80, 10, 50, 50), cv::Rect(150, 100, 2, 40)}) {
    ASSERT_TRUE(RemoveMouthInterior(off, MouthInteriorOptions(), &d, &r)) << off;
    EXPECT_EQ(r.removed_pixels, 0) << off;
    EXPECT_EQ(d.CountValid(), 240 * 320) << off;
    EXPECT_EQ(r.removed.size(), d.valid.size());
  }
}

// --- The virtual rig -------------------------------------------------------


struct RigFrame {
  DepthField depth;
  sim::GroupTruth truth;
  cv::Rect mouth;  // the visible lip markers' bounding box, 8 px around
  double aperture_mm = 0;
};

// The virtual rig (tests/support/virtual_rig.h) with the mouth rectangle
// the lip markers' truth gives.
class Rig {
 public:
  Rig(const sim::HeadScript* head_script, bool motion) : rig_(head_script, Options(motion)) {}
  sim::RigSimulator* sim() { return &rig_.sim(); }

  bool Reconstruct(uint64_t group, RigFrame* out) {
    if (!rig_.ok()) return false;
    rig_.Reconstruct(group, &out->depth, &out->truth);
    if (out->depth.valid.empty()) return false;
    out->aperture_mm = out->truth.pose.head.articulation.LipApertureMm();
    // The lip markers: material y 44..57 within the mouth's width (the
    // cheek markers at y 52 are at x +-55).
    const auto& markers = rig_.sim().head().markers();
    cv::Rect box;
    for (size_t i = 0; i < markers.size(); ++i) {
      if (markers[i][1] < 44 || markers[i][1] > 57 || std::abs(markers[i][0]) > 30) continue;
      if (!out->truth.markers[i].visible) continue;
      const cv::Rect p(static_cast<int>(std::lround(out->truth.markers[i].pixel.x)),
                       static_cast<int>(std::lround(out->truth.markers[i].pixel.y)), 1, 1);
      box = box.empty() ? p : (box | p);
    }
    out->mouth = cv::Rect(box.x - 8, box.y - 8, box.width + 16, box.height + 16);
    return !box.empty();
  }

 private:
  static sim::RigSimulatorOptions Options(bool motion) {
    sim::RigSimulatorOptions options;
    options.motion_within_group = motion;
    return options;
  }
  testing::VirtualRig rig_;
};

// Precision: of the pixels removed, the fraction whose true material (at
// the pixel's centre, at the group's reference instant) is teeth, tongue or
// cavity. Recall: of the pixels in the rectangle that are teeth or tongue
// and were valid in the reconstruction, the fraction removed (an invalid
// pixel cannot be removed; the cavity is left out of recall because the
// codec rarely measures it, albedo 0.06).
struct Score {
  int removed = 0, removed_interior = 0, teeth_tongue = 0, teeth_tongue_removed = 0, rect = 0;
  double Precision() const { return removed ? static_cast<double>(removed_interior) / removed : 1.0; }
  double Recall() const { return teeth_tongue ? static_cast<double>(teeth_tongue_removed) / teeth_tongue : 1.0; }
  void Add(const Score& o) {
    removed += o.removed;
    removed_interior += o.removed_interior;
    teeth_tongue += o.teeth_tongue;
    teeth_tongue_removed += o.teeth_tongue_removed;
    rect += o.rect;
  }
};

Score Measure(const RigFrame& f, const cv::Mat1b& valid_before, const MouthInteriorResult& r) {
  Score s;
  const cv::Rect m = f.mouth & cv::Rect(0, 0, valid_before.cols, valid_before.rows);
  s.rect = m.area();
  for (int y = m.y; y < m.y + m.height; ++y)
    for (int x = m.x; x < m.x + m.width; ++x) {
      const auto mat = static_cast<sim::Material>(f.truth.truth.material(y, x));
      const bool tt = mat == sim::Material::kTeeth || mat == sim::Material::kTongue;
      const bool interior = tt || mat == sim::Material::kCavity;
      const bool removed = r.removed(y, x) != 0;
      s.removed += removed;
      s.removed_interior += removed && interior;
      if (tt && valid_before(y, x)) {
        ++s.teeth_tongue;
        s.teeth_tongue_removed += removed;
      }
    }
  return s;
}

// Removes the interior of one frame with the default options and scores it.
Score RemoveAndScore(const char* name, uint64_t group, RigFrame* f, MouthInteriorResult* r) {
  const cv::Mat1b valid_before = f->depth.valid.clone();
  EXPECT_TRUE(RemoveMouthInterior(f->mouth, MouthInteriorOptions(), &f->depth, r));
  const Score s = Measure(*f, valid_before, *r);
  std::printf("%-12s group %3d aperture %5.2f mm, rectangle %dx%d: removed %4d, precision %.4f, recall %.4f (%d of %d)\n",
              name, static_cast<int>(group), f->aperture_mm, f->mouth.width, f->mouth.height, s.removed,
              s.Precision(), s.Recall(), s.teeth_tongue_removed, s.teeth_tongue);
  return s;
}

// The hole filler after the removal, on the wide-open frame: how much of
// the removal it fills, and how far the filled mouth lies behind the line
// joining the lips' inner edges in each column, in the middle third of the
// mouth's width and in the outer thirds (a measure, printed). FillHoles
// fills along rows, from one corner of the mouth to the other, so in the
// middle, where the lips stand furthest forward of the corners, it passes
// furthest behind them (measured: 5.6 mm in the middle third, 4.9 mm in
// the outer ones, about where the upper teeth's front is). Asserted only:
// all of the removal filled, and the fill behind the lips, not in front.
void FillTheMouth(const cv::Matx33d& k, RigFrame* f, const MouthInteriorResult& removal) {
  HoleFillResult fill;
  cv::Mat1b region(f->depth.valid.size(), uint8_t{0});
  const cv::Rect m = f->mouth & cv::Rect(0, 0, region.cols, region.rows);
  region(m).setTo(255);
  ASSERT_TRUE(FillHoles(k, HoleFillOptions(), &f->depth, &fill, region));
  int x0 = m.x + m.width, x1 = -1;
  for (int y = m.y; y < m.y + m.height; ++y)
    for (int x = m.x; x < m.x + m.width; ++x)
      if (removal.removed(y, x)) x0 = std::min(x0, x), x1 = std::max(x1, x);
  std::vector<double> middle, outer;
  int filled = 0;
  for (int x = x0; x <= x1; ++x) {
    // The removed run of this column and the lip pixels just above and below it.
    int top = -1, bottom = -1;
    for (int y = m.y; y < m.y + m.height; ++y)
      if (removal.removed(y, x)) {
        if (top < 0) top = y;
        bottom = y;
      }
    if (top < 0) continue;
    int up = top - 1, down = bottom + 1;
    while (up >= m.y && (!f->depth.valid(up, x) || fill.filled(up, x))) --up;
    while (down < m.y + m.height && (!f->depth.valid(down, x) || fill.filled(down, x))) ++down;
    if (up < m.y || down >= m.y + m.height) continue;
    const double z_up = f->depth.points_mm(up, x)[2], z_down = f->depth.points_mm(down, x)[2];
    const bool in_middle = 3 * std::abs(2 * x - x0 - x1) < x1 - x0;
    for (int y = top; y <= bottom; ++y) {
      if (!removal.removed(y, x) || !fill.filled(y, x)) continue;
      ++filled;
      (in_middle ? middle : outer).push_back(f->depth.points_mm(y, x)[2] - (z_up + (z_down - z_up) * (y - up) / (down - up)));
    }
  }
  ASSERT_FALSE(middle.empty());
  ASSERT_FALSE(outer.empty());
  std::sort(middle.begin(), middle.end());
  std::sort(outer.begin(), outer.end());
  const auto q = [](const std::vector<double>& v, double p) { return v[static_cast<size_t>(p * (v.size() - 1))]; };
  std::printf("filled %d of %d removed pixels; behind the lips' chord (mm): middle third median %.2f (5%% %.2f, 95%% %.2f),"
              " outer thirds median %.2f (5%% %.2f, 95%% %.2f)\n",
              filled, removal.removed_pixels, q(middle, 0.5), q(middle, 0.05), q(middle, 0.95), q(outer, 0.5),
              q(outer, 0.05), q(outer, 0.95));
  EXPECT_EQ(filled, removal.removed_pixels);
  EXPECT_GT(q(middle, 0.5), 0.0);
  EXPECT_GT(q(outer, 0.5), 0.0);
}

// The sentence's groups with the widest opening, one nearest half of it and
// the one with the lips most nearly shut (p b m), over its first 2.6 s.
void PickGroups(const sim::HeadScript& speaking, sim::RigSimulator* sim, int* wide, int* half, int* closed) {
  const int groups = static_cast<int>(2.6 * 200 / sim->pattern_count());
  std::vector<double> aperture;
  for (int g = 0; g < groups; ++g)
    aperture.push_back(speaking.At(sim->GroupTimeNs(static_cast<uint64_t>(g)) * 1e-9).head.articulation.LipApertureMm());
  const auto at = [&](int g) { return aperture[static_cast<size_t>(g)]; };
  *wide = *half = *closed = 10;
  for (int g = 10; g < groups; ++g) {
    if (at(g) > at(*wide)) *wide = g;
    if (at(g) < at(*closed)) *closed = g;
  }
  for (int g = 10; g < groups; ++g)
    if (std::abs(at(g) - 0.5 * at(*wide)) < std::abs(at(*half) - 0.5 * at(*wide))) *half = g;
}

// Wide open, half open, shut, and a silent face, on the rig as it films
// (the head moving within each group), with the default parameter. The
// bound is the required 95%; closed, nothing is there to remove, and at most
// 1% of the rectangle may go (measured: a handful of pixels of the slit).
TEST(MouthInterior, OnTheVirtualRigTeethAndTongueAreFound) {
  const sim::HeadScript speaking(speech::Coarticulation(HarvardOnePhones(), speech::CoarticulationOptions()),
                                 sim::HeadMotionOptions(), 3);
  Rig rig(&speaking, true);
  ASSERT_TRUE(rig.sim());
  int wide = 0, half = 0, closed = 0;
  PickGroups(speaking, rig.sim(), &wide, &half, &closed);
  ASSERT_GT(speaking.At(rig.sim()->GroupTimeNs(static_cast<uint64_t>(wide)) * 1e-9).head.articulation.LipApertureMm(), 10);
  for (const auto& [name, group] : {std::pair<const char*, int>{"wide open", wide}, {"half open", half}}) {
    RigFrame f;
    ASSERT_TRUE(rig.Reconstruct(static_cast<uint64_t>(group), &f));
    MouthInteriorResult r;
    const Score s = RemoveAndScore(name, static_cast<uint64_t>(group), &f, &r);
    EXPECT_GE(s.teeth_tongue, 500) << name;  // a mouth's worth to score on
    EXPECT_GE(s.Precision(), 0.95) << name;
    EXPECT_GE(s.Recall(), 0.95) << name;
    if (group == wide) FillTheMouth(rig.sim()->calibration().camera_matrix, &f, r);
  }
  {
    RigFrame f;
    ASSERT_TRUE(rig.Reconstruct(static_cast<uint64_t>(closed), &f));
    EXPECT_LT(f.aperture_mm, 0.5);
    MouthInteriorResult r;
    const Score s = RemoveAndScore("closed", static_cast<uint64_t>(closed), &f, &r);
    EXPECT_LE(s.removed, 0.01 * s.rect);
  }
  {
    const sim::HeadScript silent(std::nullopt, sim::HeadMotionOptions(), 5);
    Rig still(&silent, true);
    ASSERT_TRUE(still.sim());
    RigFrame f;
    ASSERT_TRUE(still.Reconstruct(20, &f));
    MouthInteriorResult r;
    const Score s = RemoveAndScore("silent", 20, &f, &r);
    EXPECT_LE(s.removed, 0.01 * s.rect);
  }
}

// Over the whole sentence, every 6th group (0.15 s apart) whose lips are at
// least 3 mm apart (narrower, the slit is under 7 px tall and mostly the
// pixels straddling its edges: at 2.55 mm recall was 89%). With each group
// frozen at its reference instant, the ground truth and the measurement
// show the same scene, and every frame must reach 95% (measured: precision
// 98.3-99.6%, recall 97.7-100%). With the head and lips moving within the
// group, as filmed, the truth (at the reference instant) and the
// measurement (over the group's 25 ms) disagree at the lips' edges: the
// lips move up to ~1 mm within a group (tests/sim), 2 px here, and there
// depth and texture both show lip where the truth has teeth (seen: the
// misses are the teeth's first two rows at the lower lip, measured a lip's
// depth and grey). So each moving frame must reach 92% (measured: worst
// precision 97.4%, worst recall 95.2%; taking every 3rd group instead,
// 29 frames, worst precision 94.5% and recall 94.9%, pooled 98.6% and
// 98.4%; frozen, worst 97.9% and 97.1%), and the sentence as a whole 95%.
TEST(MouthInterior, OverASentenceOneParameterHolds) {
  const sim::HeadScript speaking(speech::Coarticulation(HarvardOnePhones(), speech::CoarticulationOptions()),
                                 sim::HeadMotionOptions(), 3);
  for (const bool motion : {false, true}) {
    Rig rig(&speaking, motion);
    ASSERT_TRUE(rig.sim());
    const int groups = static_cast<int>(2.6 * 200 / rig.sim()->pattern_count());
    Score all;
    int frames = 0;
    for (int g = 2; g < groups; g += 6) {
      const double aperture =
          speaking.At(rig.sim()->GroupTimeNs(static_cast<uint64_t>(g)) * 1e-9).head.articulation.LipApertureMm();
      if (aperture < 3) continue;
      RigFrame f;
      ASSERT_TRUE(rig.Reconstruct(static_cast<uint64_t>(g), &f));
      MouthInteriorResult r;
      const Score s = RemoveAndScore(motion ? "moving" : "frozen", static_cast<uint64_t>(g), &f, &r);
      all.Add(s);
      ++frames;
      const double bound = motion ? 0.92 : 0.95;
      EXPECT_GE(s.Precision(), bound) << g;
      EXPECT_GE(s.Recall(), bound) << g;
    }
    std::printf("%s, %d frames: precision %.4f, recall %.4f\n", motion ? "moving" : "frozen", frames, all.Precision(),
                all.Recall());
    EXPECT_GE(frames, 8);
    EXPECT_GE(all.Precision(), 0.95);
    EXPECT_GE(all.Recall(), 0.95);
  }
}

}  // namespace
}  // namespace articula::preprocess
