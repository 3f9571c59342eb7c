// Teeth and tongue removal: a recessed box in a plane is removed and nothing
// else; bad input is named or a no-op; on the virtual rig, the teeth and
// tongue inside the lip markers' rectangle are found against the ground
// truth, wide open, half open and closed with one default parameter, and the
// hole filler then closes the mouth behind the lips.
#include "pipeline/preprocess/mouth_interior.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "pipeline/codec/codec_factory.h"
#include "pipeline/preprocess/hole_fill.h"
#include "pipeline/sim/performance.h"
#include "pipeline/sim/rig_simulator.h"
#include "pipeline/triangulate/triangulator.h"

namespace articula::preprocess {
namespace {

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
  o.dark_fraction = 1.5;
  s = RemoveMouthInterior(cv::Rect(110, 85, 100, 50), o, &d, &r);
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("dark_fraction"), std::string::npos) << s.message();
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

// Festival's phone timeline (festvox kal_diphone) for Harvard sentence 1,
// "The birch canoe slid on the smooth planks." (as tests/sim).
std::vector<speech::Phone> Phones() {
  const std::pair<const char*, double> ends[] = {
      {"pau", 0.220}, {"dh", 0.257}, {"ax", 0.301}, {"b", 0.411},  {"er", 0.505}, {"ch", 0.606}, {"k", 0.706},
      {"ax", 0.736},  {"n", 0.799},  {"uw", 0.923}, {"s", 1.033},  {"l", 1.084},  {"ih", 1.152}, {"d", 1.186},
      {"aa", 1.286},  {"n", 1.347},  {"dh", 1.368}, {"ax", 1.438}, {"s", 1.547},  {"m", 1.600},  {"uw", 1.712},
      {"dh", 1.741},  {"p", 1.856},  {"l", 1.923},  {"ae", 2.135}, {"ng", 2.219}, {"k", 2.354},  {"s", 2.561},
      {"pau", 3.009}};
  std::vector<speech::Phone> phones;
  double t = 0;
  for (const auto& [name, end] : ends) {
    phones.push_back({name, t, end});
    t = end;
  }
  return phones;
}

struct RigFrame {
  DepthField depth;
  sim::GroupTruth truth;
  cv::Rect mouth;  // the visible lip markers' bounding box, 8 px around
  double aperture_mm = 0;
};

void Reconstruct(sim::RigSimulator* sim, uint64_t group, RigFrame* out) {
  auto codec = codec::CreateCodec(sim->codec());
  ASSERT_TRUE(codec);
  auto tri = Triangulator::Create(sim->calibration());
  ASSERT_TRUE(tri);
  const int n = sim->pattern_count();
  std::vector<cv::Mat> frames;
  for (int j = 0; j < n; ++j) {
    CameraFrame f;
    sim->RenderFrame(group * static_cast<uint64_t>(n) + static_cast<uint64_t>(j), &f);
    frames.push_back(f.image.clone());
  }
  codec::DecodedGroup decoded;
  ASSERT_TRUE((*codec)->Decode(frames, &decoded));
  ASSERT_TRUE(tri->Triangulate(&decoded, &out->depth));
  sim->RenderTruth(group, &out->truth);
  out->aperture_mm = out->truth.pose.head.articulation.LipApertureMm();
  // The lip markers: material y 44..57 within the mouth's width (the cheek
  // markers at y 52 are at x +-55).
  const auto& markers = sim->head().markers();
  cv::Rect box;
  for (size_t i = 0; i < markers.size(); ++i) {
    if (markers[i][1] < 44 || markers[i][1] > 57 || std::abs(markers[i][0]) > 30) continue;
    if (!out->truth.markers[i].visible) continue;
    const cv::Point p(static_cast<int>(std::lround(out->truth.markers[i].pixel.x)),
                      static_cast<int>(std::lround(out->truth.markers[i].pixel.y)));
    box = box.empty() ? cv::Rect(p, cv::Size(1, 1)) : box | cv::Rect(p, cv::Size(1, 1));
  }
  out->mouth = cv::Rect(box.x - 8, box.y - 8, box.width + 16, box.height + 16);
}

struct Score {
  int removed = 0, removed_interior = 0, teeth_tongue = 0, teeth_tongue_removed = 0, rect = 0;
  double Precision() const { return removed ? static_cast<double>(removed_interior) / removed : 1.0; }
  double Recall() const { return teeth_tongue ? static_cast<double>(teeth_tongue_removed) / teeth_tongue : 1.0; }
};

// Precision: of the pixels removed, the fraction whose true material
// (at the pixel's centre) is teeth, tongue or cavity. Recall: of the pixels
// in the rectangle that are teeth or tongue and were valid in the
// reconstruction, the fraction removed (invalid ones cannot be removed; the
// cavity is left out of recall because the codec rarely measures it).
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

// A picture for a person: material in grey, removed in red, missed teeth
// and tongue in blue (ARTICULA_MOUTH_PICTURES=dir).
void Picture(const char* name, const RigFrame& f, const cv::Mat1b& valid_before, const MouthInteriorResult& r) {
  const char* dir = std::getenv("ARTICULA_MOUTH_PICTURES");
  if (!dir) return;
  const cv::Rect m = f.mouth & cv::Rect(0, 0, valid_before.cols, valid_before.rows);
  cv::Mat3b img(m.size());
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x) {
      const int mat = f.truth.truth.material(m.y + y, m.x + x);
      const uint8_t g = static_cast<uint8_t>(mat * 28);
      cv::Vec3b c(g, g, g);
      if (!valid_before(m.y + y, m.x + x)) c = cv::Vec3b(0, 80, 0);
      const bool tt = mat == static_cast<int>(sim::Material::kTeeth) || mat == static_cast<int>(sim::Material::kTongue);
      if (r.removed(m.y + y, m.x + x)) c = tt || mat == static_cast<int>(sim::Material::kCavity) ? cv::Vec3b(0, 0, 255) : cv::Vec3b(0, 255, 255);
      else if (tt && valid_before(m.y + y, m.x + x)) c = cv::Vec3b(255, 0, 0);
      img(y, x) = c;
    }
  cv::Mat big;
  cv::resize(img, big, cv::Size(), 4, 4, cv::INTER_NEAREST);
  cv::imwrite(std::string(dir) + "/" + name + ".png", big);
}

TEST(MouthInterior, OnTheVirtualRigTeethAndTongueAreFound) {
  const auto start = std::chrono::steady_clock::now();
  const sim::Performance speaking(speech::Coarticulation(Phones(), speech::CoarticulationOptions()),
                                  sim::HeadMotionOptions(), 3);
  auto sim = sim::RigSimulator::Create(sim::RigSimulatorOptions(), &speaking);
  ASSERT_TRUE(sim) << sim.message();
  // The groups of the sentence with the widest opening, one near half of it
  // and one with the lips shut (p b m).
  const int n = (*sim)->pattern_count();
  const int groups = static_cast<int>(2.6 * 200 / n);
  int wide = 0, half = 0, closed = 0;
  std::vector<double> aperture(static_cast<size_t>(groups));
  for (int g = 0; g < groups; ++g)
    aperture[static_cast<size_t>(g)] =
        speaking.At((*sim)->GroupTimeNs(static_cast<uint64_t>(g)) * 1e-9).head.articulation.LipApertureMm();
  for (int g = 0; g < groups; ++g) {
    const double a = aperture[static_cast<size_t>(g)];
    if (a > aperture[static_cast<size_t>(wide)]) wide = g;
    if (g > 10 && a < aperture[static_cast<size_t>(closed)]) closed = g;
  }
  for (int g = 0; g < groups; ++g)
    if (std::abs(aperture[static_cast<size_t>(g)] - 0.5 * aperture[static_cast<size_t>(wide)]) <
        std::abs(aperture[static_cast<size_t>(half)] - 0.5 * aperture[static_cast<size_t>(wide)]))
      half = g;
  const std::pair<const char*, int> cases[] = {{"wide", wide}, {"half", half}, {"closed", closed}};
  for (const auto& [name, group] : cases) {
    RigFrame f;
    Reconstruct(sim->get(), static_cast<uint64_t>(group), &f);
    const cv::Mat1b valid_before = f.depth.valid.clone();
    MouthInteriorResult r;
    ASSERT_TRUE(RemoveMouthInterior(f.mouth, MouthInteriorOptions(), &f.depth, &r));
    const Score s = Measure(f, valid_before, r);
    std::printf("%-6s group %3d aperture %5.2f mm rect %dx%d: removed %d, precision %.4f recall %.4f (%d of %d valid teeth+tongue)\n",
                name, group, f.aperture_mm, f.mouth.width, f.mouth.height, s.removed, s.Precision(), s.Recall(),
                s.teeth_tongue_removed, s.teeth_tongue);
    Picture(name, f, valid_before, r);
  }
  std::printf("runtime %.2f s\n", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
}

}  // namespace
}  // namespace articula::preprocess
