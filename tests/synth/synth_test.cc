// Synthesis paths (pipeline/synth/): slots from an alignment, the paper's
// smoothing and frame averaging exactly, and the trajectory: it reaches a
// tight phone's target, lets a loose one follow its neighbours, and closes
// a short /p/ between open vowels where the paper's path stays open.
#include <cmath>

#include <gtest/gtest.h>

#include "pipeline/synth/paper_path.h"
#include "pipeline/synth/trajectory.h"

namespace articula::synth {
namespace {

speech::Alignment Utterance(const std::vector<std::pair<std::string, double>>& phones) {
  speech::Alignment a;
  double t = 0;
  for (const auto& [p, d] : phones) {
    a.phones.push_back({p, t, t + d, -1});
    t += d;
  }
  a.duration_s = t;
  return a;
}

// A one-component space: coordinate = lip opening. AA open (mean 10), P's
// frames mostly open too (mean 6: the release) but its core closed (0), SIL 0.
model::VisemeSpace Space() {
  model::VisemeSpace s;
  s.shape.variance = Eigen::VectorXd::Constant(1, 16.0);
  s.shape.components = Eigen::MatrixXf::Ones(3, 1);
  s.shape.mean = Eigen::VectorXf::Zero(3);
  const auto cluster = [](const char* phone, double mean, double core, double var) {
    model::PhoneCluster c;
    c.phone = phone;
    c.mean = Eigen::VectorXd::Constant(1, mean);
    c.core_mean = Eigen::VectorXd::Constant(1, core);
    c.covariance = Eigen::MatrixXd::Constant(1, 1, var);
    return c;
  };
  s.clusters = {cluster("SIL", 0, 0, 1), cluster("AA", 10, 10, 0.5), cluster("P", 6, 0, 20), cluster("AH", 5, 5, 50)};
  return s;
}

TEST(PhoneSlots, OnePhonePerTenMillisecondsWithItsPlace) {
  const auto slots = SlotsOf(Utterance({{"SIL", 0.05}, {"AA", 0.1}, {"P", 0.03}}));
  ASSERT_EQ(slots.size(), 18u);
  EXPECT_EQ(slots[4].phone, "SIL");
  EXPECT_EQ(slots[5].phone, "AA");
  EXPECT_EQ(slots[5].slot_in_phone, 0);
  EXPECT_EQ(slots[14].slot_in_phone, 9);
  EXPECT_EQ(slots[14].phone_slots, 10);
  EXPECT_EQ(slots[17].phone, "P");
  EXPECT_EQ(slots[17].phone_slots, 3);
}

TEST(PaperPath, TheFilterAndTheFourSlotAverageExactly) {
  const model::VisemeSpace space = Space();
  const auto slots = SlotsOf(Utterance({{"SIL", 0.04}, {"AA", 0.08}}));  // 4 SIL, 8 AA
  const Eigen::MatrixXf means = SlotMeans(space, slots);
  // Slot 2: 0.1 a1 + 0.5 a2 + 0.3 a3 + 0.1 a5 = 0.1 * 10 (slot 5 is AA).
  const Eigen::MatrixXf path = PaperPath(space, slots, 100);
  ASSERT_EQ(path.cols(), 12);
  EXPECT_NEAR(path(0, 2), 1.0, 1e-6);
  EXPECT_NEAR(path(0, 3), 0.1 * 0 + 0.5 * 0 + 0.3 * 10 + 0.1 * 10, 1e-6);
  // At 25 fps frame f averages slots 4f..4f+3.
  const Eigen::MatrixXf frames = PaperPath(space, slots, 25);
  ASSERT_EQ(frames.cols(), 3);
  EXPECT_NEAR(frames(0, 0), (path(0, 0) + path(0, 1) + path(0, 2) + path(0, 3)) / 4, 1e-6);
  EXPECT_NEAR(frames(0, 2), 10, 1e-6);
  EXPECT_NEAR(means(0, 4), 10, 1e-6);
}

TEST(Trajectory, ClosesAShortBilabialThatThePapersPathLeavesOpen) {
  const model::VisemeSpace space = Space();
  const auto slots = SlotsOf(Utterance({{"AA", 0.15}, {"P", 0.06}, {"AA", 0.15}}));
  const Eigen::MatrixXf paper = PaperPath(space, slots, 100);
  auto traj = TrajectorySlots(space, slots);
  ASSERT_TRUE(traj) << traj.message();
  float paper_min = 1e9f, traj_min = 1e9f;
  for (int i = 15; i < 21; ++i) {
    paper_min = std::min(paper_min, paper(0, i));
    traj_min = std::min(traj_min, (*traj)(0, i));
  }
  // The paper's means: P's cluster mean (6) smoothed between the vowels' 10.
  EXPECT_GT(paper_min, 5.5f);
  // The trajectory reaches the closure's core within a millimetre's worth
  // (the lips' coordinate here is in mm of opening).
  EXPECT_LT(traj_min, 1.0f);
  // And the vowels' middles reach their tight target.
  EXPECT_NEAR((*traj)(0, 7), 10, 0.5);
  EXPECT_NEAR((*traj)(0, 28), 10, 0.5);
}

TEST(Trajectory, ALooseShortPhoneFollowsItsNeighbours) {
  const model::VisemeSpace space = Space();
  // AH is loose (within-cluster variance 50 against the component's 16).
  const auto slots = SlotsOf(Utterance({{"AA", 0.15}, {"AH", 0.03}, {"AA", 0.15}}));
  auto traj = TrajectorySlots(space, slots);
  ASSERT_TRUE(traj) << traj.message();
  EXPECT_GT((*traj)(0, 16), 8.5f);  // stays near the vowels' 10, not AH's 5
  TrajectoryOptions bad;
  bad.smoothness = 0;
  EXPECT_FALSE(TrajectorySlots(space, slots, bad));
}

}  // namespace
}  // namespace articula::synth
