// The incremental height-map builder gives the same map as sampling every
// row, for poses that move the mouth, the jaw and the lids.
#include <cmath>

#include <gtest/gtest.h>

#include "pipeline/sim/head_height_map.h"

namespace articula::sim {
namespace {

TEST(HeightMapBuilder, EqualsAFullBuild) {
  const HeadModel head;
  const HeightMapBuilder builder(head);
  HeadPose poses[3];
  poses[0].articulation.jaw_open_mm = 14;
  poses[0].articulation.lip_spread = 0.8;
  poses[1].articulation.lip_round = 1;
  poses[1].articulation.jaw_open_mm = 6;
  poses[1].blink = 0.6;
  poses[2].articulation.lip_closure = 1;
  poses[2].blink = 1;
  for (const HeadPose& pose : poses) {
    const auto full = BuildHeightMap(head, pose);
    const auto fast = builder.Build(pose);
    ASSERT_EQ(full->z.size(), fast->z.size());
    int differ = 0, material = 0;
    for (int r = 0; r < full->z.rows; ++r)
      for (int c = 0; c < full->z.cols; ++c) {
        const float a = full->z(r, c), b = fast->z(r, c);
        if (std::isnan(a) != std::isnan(b) || (!std::isnan(a) && std::abs(a - b) > 1e-3f)) ++differ;
        material += full->material(r, c) != fast->material(r, c);
      }
    // Warm starts change where the inversion stops by under a micrometre, so
    // a sample exactly on a border (material, or the face's edge: samples
    // (+-63, -40) lie on it) may land on the other side.
    EXPECT_LE(differ, 4);
    EXPECT_LE(material, 20);
    EXPECT_NEAR(full->z_min, fast->z_min, 1e-3);
    EXPECT_NEAR(full->z_max, fast->z_max, 1e-3);
  }
}

}  // namespace
}  // namespace articula::sim
