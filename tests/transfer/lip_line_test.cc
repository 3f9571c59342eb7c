// The lip line: from the source's lips (midway between the lowest rising
// and the highest falling point), and placed by a target's texture (the
// middle of the lips' dark band) on the rig's second person, whose lips
// meet at its mouth line.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "pipeline/sim/head_model.h"
#include "pipeline/sim/neutral_mesh.h"
#include "pipeline/transfer/lip_line.h"

namespace articula::transfer {
namespace {

bool Same(const LipLine& a, const LipLine& b) {
  if (a.first != b.first || a.last != b.last) return false;
  for (int c = a.first; c <= a.last; ++c)
    if (a.y[static_cast<size_t>(c)] != b.y[static_cast<size_t>(c)]) return false;
  return true;
}

TEST(LipLine, LiesMidwayBetweenTheLipsOfTheSource) {
  std::vector<Eigen::Vector3f> fitted;
  std::vector<float> rise;
  for (float x = -15; x <= 15; x += 1) {
    for (float y = 35; y <= 45; y += 1) fitted.emplace_back(x, y, 0), rise.push_back(-1);  // the upper lip rises
    for (float y = 49; y <= 60; y += 1) fitted.emplace_back(x, y, 0), rise.push_back(3);   // the lower lip falls
    fitted.emplace_back(x, 20, 0), rise.push_back(0);                                      // the nose stays
  }
  const LipLine line = LipLineFromSource(fitted, rise, 0);
  ASSERT_FALSE(line.empty());
  for (int b = line.first; b <= line.last; ++b) EXPECT_NEAR(line.y[static_cast<size_t>(b)], 47, 1e-4) << b;
  EXPECT_LE(line.ColumnX(line.first), -15);  // the corners carried on past the last lip point
  EXPECT_GE(line.ColumnX(line.last), 15);
  EXPECT_EQ(line.Side({0, 46, 0}), 1);
  EXPECT_EQ(line.Side({0, 48, 0}), 0);
  EXPECT_EQ(line.Side({0, 30, 0}), -1);  // farther than reach_mm
  EXPECT_EQ(line.Side({40, 47, 0}), -1);  // beyond the mouth
}

TEST(LipLine, TheTargetsTextureMovesItToItsOwnLipsAndCorners) {
  const sim::HeadModel head(sim::Identity::PersonB());
  auto face = sim::MakeNeutralMesh(head);
  ASSERT_TRUE(face) << face.message();
  const Mesh& target = face->mesh;  // head coordinates, lips closed, a grey value per vertex
  // A source line 3 mm too low, over the middle 36 mm of B's 55 mm mouth.
  std::vector<Eigen::Vector3f> fitted;
  std::vector<float> rise;
  for (float x = -16; x <= 16; x += 1) {
    fitted.emplace_back(x, static_cast<float>(head.mouth_y()) + 2, 0), rise.push_back(-1);
    fitted.emplace_back(x, static_cast<float>(head.mouth_y()) + 4, 0), rise.push_back(1);
  }
  LipLine line = LipLineFromSource(fitted, rise, 0);
  ASSERT_FALSE(line.empty());
  const LipLine untextured = line;
  RefineLipLineOnTexture(target, {}, &line);
  // Each band's middle is placed to about a vertex spacing (1.6 mm); one
  // smooth line through 20-odd of them is good to a few tenths on average,
  // and nowhere off by half a spacing (a vertex's side is then right).
  EXPECT_GE(line.from_texture, 20);
  double sum = 0;
  for (int b = line.first; b <= line.last; ++b) {
    EXPECT_NEAR(line.y[static_cast<size_t>(b)], head.mouth_y(), 0.8) << "column at x " << line.ColumnX(b);
    sum += std::abs(line.y[static_cast<size_t>(b)] - head.mouth_y());
  }
  EXPECT_LE(sum / (line.last - line.first + 1), 0.3);
  double worst = 0;
  for (int b = line.first; b <= line.last; ++b) worst = std::max(worst, std::abs(line.y[static_cast<size_t>(b)] - head.mouth_y()));
  std::printf("B's lip line from its texture: %d columns, %.1f to %.1f mm across, off the true line by %.2f mm on average, "
              "%.2f at worst\n", line.last - line.first + 1, line.ColumnX(line.first), line.ColumnX(line.last),
              sum / (line.last - line.first + 1), worst);
  // Carried out towards B's corners (27.5 mm from the midline), where the band thins.
  EXPECT_LE(line.ColumnX(line.first), -22);
  EXPECT_GE(line.ColumnX(line.last), 22);

  // No texture, or one without a darker band: the source's line stays.
  Mesh bare = target;
  bare.grey.clear();
  LipLine kept = untextured;
  RefineLipLineOnTexture(bare, {}, &kept);
  EXPECT_EQ(kept.from_texture, 0);
  EXPECT_TRUE(Same(kept, untextured));
  bare.grey.assign(target.vertices_mm.size(), 140);
  RefineLipLineOnTexture(bare, {}, &kept);
  EXPECT_EQ(kept.from_texture, 0);
  EXPECT_TRUE(Same(kept, untextured));
}

}  // namespace
}  // namespace articula::transfer
