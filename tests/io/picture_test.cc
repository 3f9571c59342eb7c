// Figure pictures: the mesh rendering lands where its box and margin put it
// (to a pixel), shades by the angle to the light, keeps the nearest surface,
// leaves holes at missing vertices; the colour ramp runs blue to red; the
// gallery's size is its cells and caption bands; bar heights and scatter dots
// sit where the chart's axes map them.
#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "pipeline/io/mesh_picture.h"
#include "pipeline/io/plot_picture.h"

namespace articula::io {
namespace {

struct TestMesh {
  std::vector<cv::Vec3f> vertices;
  std::vector<uint32_t> faces;
};

// Appends the quad a, b, c, d (in order round it) as two triangles.
void AddQuad(TestMesh* m, cv::Vec3f a, cv::Vec3f b, cv::Vec3f c, cv::Vec3f d) {
  const auto i = static_cast<uint32_t>(m->vertices.size());
  m->vertices.insert(m->vertices.end(), {a, b, c, d});
  m->faces.insert(m->faces.end(), {i, i + 1, i + 2, i, i + 2, i + 3});
}

TestMesh Square(float x0, float y0, float x1, float y1, float z) {
  TestMesh m;
  AddQuad(&m, {x0, y0, z}, {x1, y0, z}, {x1, y1, z}, {x0, y1, z});
  return m;
}

bool IsBackground(const cv::Vec3b& p) { return p == kMeshBackground; }

// The documented fit: the box scaled uniformly into the image less the margin, centred. Returns the
// pixel rectangle (continuous coordinates, pixel (c, r) centred at (c + 0.5, r + 0.5)) of `inner`.
cv::Rect2d ExpectedRect(const MeshView& v, const cv::Rect2d& box, const cv::Rect2d& inner) {
  const double s = std::min(v.width * (1 - 2 * v.margin) / box.width, v.height * (1 - 2 * v.margin) / box.height);
  const double u0 = v.width / 2.0 - (box.x + box.width / 2) * s, v0 = v.height / 2.0 - (box.y + box.height / 2) * s;
  return {u0 + inner.x * s, v0 + inner.y * s, inner.width * s, inner.height * s};
}

// Pixels whose centres are more than 1 px inside `r` are drawn, more than 1 px outside are background.
void ExpectFillsExactly(const cv::Mat3b& img, const cv::Rect2d& r) {
  int inside_bad = 0, outside_bad = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const double u = x + 0.5, v = y + 0.5;
      const bool in = u > r.x + 1 && u < r.x + r.width - 1 && v > r.y + 1 && v < r.y + r.height - 1;
      const bool out = u < r.x - 1 || u > r.x + r.width + 1 || v < r.y - 1 || v > r.y + r.height + 1;
      if (in && IsBackground(img(y, x))) ++inside_bad;
      if (out && !IsBackground(img(y, x))) ++outside_bad;
    }
  EXPECT_EQ(inside_bad, 0) << "rect " << r;
  EXPECT_EQ(outside_bad, 0) << "rect " << r;
}

TEST(MeshPicture, FlatSquareFillsTheRectangleItsBoxAndMarginGive) {
  const TestMesh sq = Square(-10, -10, 10, 10, 100);
  MeshView view;
  // Own box: 21.6 px/mm (the width limits), so x 24..456, y 64..496.
  const cv::Mat3b own = RenderMesh(sq.vertices, sq.faces, view);
  ASSERT_EQ(own.size(), cv::Size(480, 560));
  const cv::Rect2d r = ExpectedRect(view, {-10, -10, 20, 20}, {-10, -10, 20, 20});
  EXPECT_NEAR(r.x, 24, 1e-9);
  EXPECT_NEAR(r.y, 64, 1e-9);
  ExpectFillsExactly(own, r);
  // Camera-facing and flat: one shade all over.
  const cv::Vec3b centre = own(280, 240);
  int other = 0;
  for (int y = 66; y < 494; ++y)
    for (int x = 26; x < 454; ++x) other += own(y, x) != centre;
  EXPECT_EQ(other, 0);

  // Given boxes: one the height limits, one off-centre, with another margin.
  for (const auto& [box, margin] :
       {std::pair{cv::Rect2d(-20, -30, 40, 60), 0.05}, std::pair{cv::Rect2d(-10, -10, 40, 20), 0.1}}) {
    view.box_mm = box;
    view.margin = margin;
    ExpectFillsExactly(RenderMesh(sq.vertices, sq.faces, view), ExpectedRect(view, box, {-10, -10, 20, 20}));
  }
}

cv::Vec3b RenderPlaneFacing(cv::Vec3d n, bool reverse = false) {
  n = cv::normalize(n);
  const cv::Vec3d t1 = cv::normalize(n.cross(cv::Vec3d(0, 1, 0))), t2 = n.cross(t1);
  const cv::Vec3d c(0, 0, 100);
  auto p = [&](double a, double b) { return cv::Vec3f(c + 12 * a * t1 + 12 * b * t2); };
  TestMesh m;
  if (reverse) AddQuad(&m, p(-1, 1), p(1, 1), p(1, -1), p(-1, -1));
  else AddQuad(&m, p(-1, -1), p(1, -1), p(1, 1), p(-1, 1));
  MeshView view;
  view.box_mm = {-15, -15, 30, 30};
  return RenderMesh(m.vertices, m.faces, view)(280, 240);
}

int Brightness(const cv::Vec3b& p) { return p[0] + p[1] + p[2]; }

TEST(MeshPicture, ShadingFollowsTheAngleToTheLight) {
  const cv::Vec3d light = MeshView().light;
  const cv::Vec3b toward = RenderPlaneFacing(light), face_on = RenderPlaneFacing({0, 0, -1}),
                  away = RenderPlaneFacing({-light[0], -light[1], light[2]});
  ASSERT_FALSE(IsBackground(toward));
  ASSERT_FALSE(IsBackground(away));
  // cos to the light: 1, 0.84, 0.42.
  EXPECT_GT(Brightness(toward), Brightness(face_on));
  EXPECT_GT(Brightness(face_on), Brightness(away));
  EXPECT_GT(Brightness(toward), 1.5 * Brightness(away));
  // Two-sided: the winding does not matter.
  EXPECT_EQ(RenderPlaneFacing(light, true), toward);
  EXPECT_EQ(RenderPlaneFacing({-light[0], -light[1], light[2]}, true), away);
}

TEST(MeshPicture, NearerSurfaceOccludesFartherInEitherOrder) {
  const TestMesh far = Square(-10, -10, 10, 10, 100), near = Square(-5, -5, 15, 15, 50);
  MeshView view;
  view.box_mm = {-20, -20, 40, 40};  // 10.8 px/mm, (0, 0) at pixel (240, 280)
  const cv::Vec3b red(0, 0, 255), green(0, 255, 0);
  for (bool near_first : {false, true}) {
    TestMesh m;
    std::vector<cv::Vec3b> colour;
    for (const auto* part : near_first ? std::vector{&near, &far} : std::vector{&far, &near}) {
      const auto base = static_cast<uint32_t>(m.vertices.size());
      m.vertices.insert(m.vertices.end(), part->vertices.begin(), part->vertices.end());
      for (uint32_t i : part->faces) m.faces.push_back(base + i);
      colour.insert(colour.end(), part->vertices.size(), part == &far ? red : green);
    }
    const cv::Mat3b img = RenderMesh(m.vertices, m.faces, view, colour);
    auto at = [&](double x_mm, double y_mm) {
      return img(static_cast<int>(280 + y_mm * 10.8), static_cast<int>(240 + x_mm * 10.8));
    };
    for (const cv::Vec3b& p : {at(2, 2), at(-4, 9), at(9, -4)}) {  // overlap: the near square
      EXPECT_EQ(p[2], 0) << "near first " << near_first;
      EXPECT_GT(p[1], 150);
    }
    EXPECT_EQ(at(-8, -8)[1], 0);  // the far square alone
    EXPECT_GT(at(-8, -8)[2], 150);
    EXPECT_GT(at(12, 12)[1], 150);  // the near square alone
    EXPECT_TRUE(IsBackground(at(-12, 12)));
  }
}

TEST(MeshPicture, MissingVerticesLeaveHoles) {
  // A 1 mm grid over 20 x 20 mm, the centre vertex missing: its six triangles (3 mm^2) are not drawn.
  TestMesh m;
  constexpr int kN = 21;
  for (int j = 0; j < kN; ++j)
    for (int i = 0; i < kN; ++i) m.vertices.push_back(cv::Vec3f(i - 10.0f, j - 10.0f, 100));
  for (int j = 0; j + 1 < kN; ++j)
    for (int i = 0; i + 1 < kN; ++i) {
      const uint32_t a = j * kN + i, b = a + 1, c = a + kN, d = c + 1;
      m.faces.insert(m.faces.end(), {a, b, c, b, d, c});
    }
  m.vertices[10 * kN + 10] = cv::Vec3f(std::nanf(""), std::nanf(""), std::nanf(""));
  MeshView view;  // its own box: the missing vertex is left out of it, 21.6 px/mm as for the whole grid
  const cv::Mat3b img = RenderMesh(m.vertices, m.faces, view);
  EXPECT_TRUE(IsBackground(img(280, 240)));
  EXPECT_FALSE(IsBackground(img(280, 240 + 33)));  // 1.5 mm off: the next ring of triangles
  EXPECT_FALSE(IsBackground(img(280 + 33, 240)));
  int hole = 0;
  for (int y = 64; y < 496; ++y)
    for (int x = 24; x < 456; ++x) hole += IsBackground(img(y, x));
  // 3 mm^2 = 1400 px, to half a pixel along its 6.8 mm (147 px) rim.
  EXPECT_NEAR(hole, 3 * 21.6 * 21.6, 75);
}

TEST(MeshPicture, ColourRampRunsBlueToRedAndClamps) {
  std::vector<float> sweep;
  for (int i = 0; i <= 100; ++i) sweep.push_back(i / 100.0f);
  const std::vector<cv::Vec3b> c = ColourRamp(sweep, 0, 1);
  cv::Mat3b hsv;
  cv::cvtColor(cv::Mat3b(c, true).reshape(3, 1), hsv, cv::COLOR_BGR2HSV_FULL);  // hue 0..255 for 0..360 deg
  EXPECT_GT(hsv(0, 0)[0] * 360 / 256, 200);   // blue
  EXPECT_LT(hsv(0, 100)[0] * 360 / 256, 10);  // red
  for (int i = 1; i <= 100; ++i) EXPECT_LE(hsv(0, i)[0], hsv(0, i - 1)[0]) << "at " << i;
  const std::vector<cv::Vec3b> clamped = ColourRamp({-3, 7, 2.0f, 4.5f, std::nanf("")}, 2, 4.5f);
  EXPECT_EQ(clamped[0], clamped[2]);
  EXPECT_EQ(clamped[1], clamped[3]);
  EXPECT_EQ(clamped[2], c[0]);
  EXPECT_EQ(clamped[3], c[100]);
  EXPECT_EQ(clamped[4], cv::Vec3b(128, 128, 128));

  // As a tint: blue left, red right.
  const TestMesh sq = Square(-10, -10, 10, 10, 100);
  const cv::Mat3b img = RenderMesh(sq.vertices, sq.faces, MeshView(), ColourRamp({0, 1, 1, 0}, 0, 1));
  EXPECT_GT(img(280, 30)[0], 2 * img(280, 30)[2]);
  EXPECT_GT(img(280, 450)[2], 2 * img(280, 450)[0]);
}

TEST(MeshPicture, BadInputIsNamed) {
  const TestMesh sq = Square(-10, -10, 10, 10, 100);
  auto message = [](auto f) {
    try {
      f();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  std::vector<uint32_t> short_faces = sq.faces, bad_index = sq.faces;
  short_faces.pop_back();
  bad_index[4] = 4;
  EXPECT_NE(message([&] { RenderMesh(sq.vertices, short_faces, {}); }).find("multiple of 3"), std::string::npos);
  EXPECT_NE(message([&] { RenderMesh(sq.vertices, bad_index, {}); }).find("faces[4] = 4"), std::string::npos);
  EXPECT_NE(message([&] { RenderMesh(sq.vertices, sq.faces, {}, {cv::Vec3b()}); }).find("colour"), std::string::npos);
  MeshView bad;
  bad.margin = 0.5;
  EXPECT_NE(message([&] { RenderMesh(sq.vertices, sq.faces, bad); }).find("margin"), std::string::npos);
  EXPECT_NE(message([&] { Gallery({cv::Mat3b(4, 4)}, {}, 0); }).find("columns"), std::string::npos);
  EXPECT_NE(message([&] { Gallery({cv::Mat3b(4, 4)}, {"a", "b"}, 1); }).find("captions"), std::string::npos);
  EXPECT_NE(message([&] { BarChart({}, "", "", "", {100, 100}); }).find("200x150"), std::string::npos);
  // No finite vertex: background only.
  const std::vector<cv::Vec3f> none(4, cv::Vec3f(std::nanf(""), 0, 0));
  EXPECT_EQ(cv::norm(RenderMesh(none, sq.faces, {}), cv::Mat3b(560, 480, kMeshBackground), cv::NORM_INF), 0);
}

TEST(MeshPicture, GalleryIsCellsAndCaptionBands) {
  std::vector<cv::Mat3b> tiles;
  for (int i = 0; i < 5; ++i) tiles.push_back(cv::Mat3b(80, 100, cv::Vec3b(10 * i, 200, 50)));
  tiles[2] = cv::Mat3b(60, 90, cv::Vec3b(20, 200, 50));  // smaller: centred at the top of its cell
  const cv::Mat3b g = Gallery(tiles, {"a", "b", "c", "d", "e"}, 3);
  ASSERT_EQ(g.size(), cv::Size(3 * 100, 2 * (80 + kGalleryCaptionPx)));
  const int pitch = 80 + kGalleryCaptionPx;
  EXPECT_EQ(g(pitch + 40, 100 + 50), tiles[4](40, 50));  // tile 4: row 1, column 1
  EXPECT_EQ(g(0, 205), tiles[2](0, 0));
  EXPECT_TRUE(IsBackground(g(0, 202)));
  EXPECT_TRUE(IsBackground(g(70, 250)));
  EXPECT_TRUE(IsBackground(g(pitch + 40, 250)));  // no sixth tile
  // Each caption is drawn in its band, under its tile.
  for (int i = 0; i < 5; ++i) {
    const cv::Rect band((i % 3) * 100, (i / 3) * pitch + 80, 100, kGalleryCaptionPx);
    cv::Mat1b ink;
    cv::inRange(g(band), cv::Scalar(100, 100, 100), cv::Scalar(255, 255, 255), ink);
    EXPECT_GT(cv::countNonZero(ink), 5) << "caption " << i;
  }
  EXPECT_EQ(Gallery(tiles, {}, 8).size(), cv::Size(5 * 100, 80 + kGalleryCaptionPx));
  EXPECT_TRUE(Gallery({}, {}, 3).empty());
}

// Rows of exactly `colour` in column x.
int CountInColumn(const cv::Mat3b& img, int x, const cv::Scalar& colour) {
  const cv::Vec3b c(colour[0], colour[1], colour[2]);
  int n = 0;
  for (int y = 0; y < img.rows; ++y) n += img(y, x) == c;
  return n;
}

TEST(PlotPicture, BarHeightsAreProportionalToValues) {
  const cv::Scalar blue(200, 120, 30), orange(30, 130, 250);
  PlotAxes axes;
  const cv::Mat3b img =
      BarChart({{"", {2, 1}, blue}}, "Explained variance", "component", "fraction", {900, 500}, &axes);
  ASSERT_EQ(img.size(), cv::Size(900, 500));
  EXPECT_EQ(axes.y_min, 0);
  EXPECT_GE(axes.y_max, 2);
  const int x1 = static_cast<int>(std::lround(axes.ToPixel(1, 0).x));
  const int x2 = static_cast<int>(std::lround(axes.ToPixel(2, 0).x));
  const int h1 = CountInColumn(img, x1, blue), h2 = CountInColumn(img, x2, blue);
  EXPECT_NEAR(h1, 2 * h2, 2);
  EXPECT_NEAR(h1, 2 * axes.area.height / (axes.y_max - axes.y_min), 2);
  // The bar stands on the x axis.
  EXPECT_EQ(img(axes.area.y + axes.area.height - 1, x1), cv::Vec3b(200, 120, 30));
  EXPECT_EQ(CountInColumn(img, static_cast<int>(axes.ToPixel(1.5, 0).x), blue), 0);  // between the bars
  EXPECT_EQ(axes.area.x + axes.area.width, 900 - 22);  // unnamed: no legend beside the plot

  // Two series side by side, series 0 left of x = i + 1; a legend names them.
  const cv::Mat3b two = BarChart({{"weighted", {0.5, 0.3, 0.1}, blue}, {"plain", {0.4, 0.35, -0.1}, orange}},
                                 "Explained variance", "component", "fraction", {900, 500}, &axes);
  EXPECT_LT(axes.y_min, 0);
  const double px_per_unit = axes.area.height / (axes.y_max - axes.y_min);
  for (int i = 0; i < 3; ++i) {
    const double centre = axes.ToPixel(i + 1, 0).x;
    const int left = static_cast<int>(centre - 0.2 * (axes.ToPixel(2, 0).x - axes.ToPixel(1, 0).x));
    const int right = static_cast<int>(centre + 0.2 * (axes.ToPixel(2, 0).x - axes.ToPixel(1, 0).x));
    const double v0[] = {0.5, 0.3, 0.1}, v1[] = {0.4, 0.35, -0.1};
    EXPECT_NEAR(CountInColumn(two, left, blue), v0[i] * px_per_unit, 2) << "bar " << i;
    EXPECT_NEAR(CountInColumn(two, right, orange), std::abs(v1[i]) * px_per_unit, 2) << "bar " << i;
    EXPECT_EQ(CountInColumn(two, left, orange), 0);
  }
  // The negative bar hangs below the zero line.
  const int right3 = static_cast<int>(axes.ToPixel(3.2, 0).x);
  EXPECT_EQ(two(static_cast<int>(axes.ToPixel(0, -0.05).y), right3), cv::Vec3b(30, 130, 250));
  EXPECT_NE(two(static_cast<int>(axes.ToPixel(0, 0.05).y), right3), cv::Vec3b(30, 130, 250));
  // Legend swatches right of the plot.
  const cv::Rect legend(axes.area.x + axes.area.width + 1, 0, 900 - axes.area.x - axes.area.width - 1, 500);
  EXPECT_GT(CountInColumn(two(legend).clone(), 20, blue), 8);
  EXPECT_GT(CountInColumn(two(legend).clone(), 20, orange), 8);
}

TEST(PlotPicture, ScatterPointsSitAtTheirMappedPixelInTheirClassColour) {
  const std::vector<ScatterPoint> points = {{0, 0, 0}, {10, 0, 1}, {0, 5, 2}, {10, 5, 3}, {4, 2, 21}, {7, 1, -1}};
  const std::vector<std::string> names = {"bilabial", "labiodental", "rounded", "open"};
  PlotAxes axes;
  const cv::Mat3b img = ScatterPlot(points, names, "Viseme space", "PC 1", "PC 2", {800, 700}, &axes);
  ASSERT_EQ(img.size(), cv::Size(800, 700));
  // 5% padding around the data.
  EXPECT_DOUBLE_EQ(axes.x_min, -0.5);
  EXPECT_DOUBLE_EQ(axes.x_max, 10.5);
  EXPECT_DOUBLE_EQ(axes.y_min, -0.25);
  EXPECT_DOUBLE_EQ(axes.y_max, 5.25);
  EXPECT_LT(axes.ToPixel(0, 5).y, axes.ToPixel(0, 0).y);  // y up
  EXPECT_EQ(ClassColour(21), ClassColour(1));
  EXPECT_NE(ClassColour(0), ClassColour(10));
  for (const ScatterPoint& p : points) {
    const cv::Point2d at = axes.ToPixel(p.x, p.y);
    const cv::Scalar s = ClassColour(p.cls);
    const cv::Vec3b c(s[0], s[1], s[2]);
    EXPECT_EQ(img(static_cast<int>(std::lround(at.y)), static_cast<int>(std::lround(at.x))), c) << p.x << "," << p.y;
    // The dot of that colour is centred there.
    double sx = 0, sy = 0;
    int n = 0;
    for (int y = static_cast<int>(at.y) - 8; y <= static_cast<int>(at.y) + 8; ++y)
      for (int x = static_cast<int>(at.x) - 8; x <= static_cast<int>(at.x) + 8; ++x)
        if (img(y, x) == c) sx += x, sy += y, ++n;
    ASSERT_GT(n, 20);
    EXPECT_NEAR(sx / n, at.x, 0.75);
    EXPECT_NEAR(sy / n, at.y, 0.75);
  }
  // The legend names each class beside a swatch of its colour.
  const cv::Rect legend(axes.area.x + axes.area.width + 1, 0, 800 - axes.area.x - axes.area.width - 1, 700);
  for (int k = 0; k < 4; ++k) {
    const cv::Scalar s = ClassColour(k);
    cv::Mat1b hit;
    cv::inRange(img(legend), s, s, hit);
    EXPECT_GT(cv::countNonZero(hit), 30) << names[k];
  }
}

}  // namespace
}  // namespace articula::io
