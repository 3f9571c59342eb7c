// Synthesis paths (pipeline/synth/): slots from an alignment, the paper's
// smoothing and frame averaging exactly, and the trajectory: it reaches a
// tight phone's target, lets a loose one follow its neighbours, and closes
// a short /p/ between open vowels where the paper's path stays open; the
// dominance model learns back the targets, rates and closure strength that
// made its training frames, and closes the same /p/.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "pipeline/synth/dominance.h"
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

// Training frames made by a known dominance model: phones of 2-5 frames at
// 40 Hz drawn from SIL, AA, P, AH, IY; the space's cluster statistics are
// the blurred ones (AA's mean 10 where its target is 12).
struct Made {
  model::VisemeSpace space;
  DominanceModel truth;
};

Made MadeByDominance() {
  Made m;
  m.space = Space();
  model::PhoneCluster iy = m.space.clusters[1];
  iy.phone = "IY";
  iy.mean = iy.core_mean = Eigen::VectorXd::Constant(1, -5);
  m.space.clusters.push_back(iy);
  DominanceModel& t = m.truth;
  t.targets = Eigen::MatrixXd(1, 5);
  t.targets << 0, 12, 0, 4, -6;  // SIL AA P AH IY; P's target is its core
  // The strengths LearnDominance gives these clusters (total variance 16, floor 0.05).
  t.strength = {16 / (1 + 0.8), 16 / (0.5 + 0.8), 10 * 20.0, 16 / (50 + 0.8), 16 / (0.5 + 0.8)};
  t.closure = {false, false, true, false, false};
  t.rate = 25;
  t.closure_rate = 60;
  t.closure_strength = 10;
  std::mt19937 rng(11);
  std::vector<PhoneSlot> slots;
  for (int occurrence = 0; slots.size() < 1200; ++occurrence) {
    const int c = static_cast<int>(rng() % 5);
    const int n = 2 + static_cast<int>(rng() % 4);
    for (int i = 0; i < n; ++i) slots.push_back({occurrence, m.space.clusters[static_cast<size_t>(c)].phone, i, n});
  }
  // One slot per 25 ms frame: the path at each frame's middle.
  const Eigen::MatrixXf a = DominancePath(m.space, t, slots, 40, 0.025);
  for (size_t i = 0; i < slots.size(); ++i) {
    model::SpaceFrame f;
    f.time_ns = static_cast<int64_t>((static_cast<double>(i) + 0.5) * 25e6);
    f.phone = slots[i].phone;
    f.occurrence = static_cast<uint32_t>(slots[i].phone_index);
    f.coordinates = a.col(static_cast<Eigen::Index>(i));
    m.space.frames.push_back(f);
  }
  return m;
}

TEST(Dominance, LearnsBackTheTargetsAndRatesThatMadeItsTrainingFrames) {
  const Made made = MadeByDominance();
  auto learned = LearnDominance(made.space);
  ASSERT_TRUE(learned) << learned.message();
  EXPECT_EQ(learned->frames, static_cast<int>(made.space.frames.size()));
  EXPECT_EQ(learned->runs, 1);
  EXPECT_DOUBLE_EQ(learned->rate, 25);
  EXPECT_DOUBLE_EQ(learned->closure_rate, 60);
  EXPECT_DOUBLE_EQ(learned->closure_strength, 10);
  // The ridge (20 frames' worth towards the blurred cores) against ~240
  // frames per phone leaves a small pull on the tight phones: within 0.3
  // of 12 and -6. AH is loose (strength 0.3 against their 12): its frames
  // show mostly its neighbours, so the pull towards its core (5) is larger.
  EXPECT_NEAR(learned->targets(0, 1), 12, 0.3);
  EXPECT_NEAR(learned->targets(0, 4), -6, 0.3);
  EXPECT_NEAR(learned->targets(0, 3), 4, 1.0);
  EXPECT_DOUBLE_EQ(learned->targets(0, 2), 0);  // the closure keeps its core
  EXPECT_LT(learned->rms, 0.2 * learned->core_rms);
}

TEST(Dominance, ClosesAShortBilabialBetweenOpenVowels) {
  const Made made = MadeByDominance();
  auto learned = LearnDominance(made.space);
  ASSERT_TRUE(learned) << learned.message();
  const auto slots = SlotsOf(Utterance({{"AA", 0.15}, {"P", 0.06}, {"AA", 0.15}}));
  const Eigen::MatrixXf path = DominancePath(made.space, *learned, slots, 100);
  // The closure's middle (slots 15-20): the lips within 1 of shut, where
  // the paper's path stays above 5.5 (ClosesAShortBilabialThatThePapersPathLeavesOpen).
  EXPECT_LT(path.middleCols(16, 4).maxCoeff(), 1.0f);
  EXPECT_GT(path(0, 7), 11.0f);
  // A convex blend: never beyond the targets.
  EXPECT_LE(path.maxCoeff(), 12.0f + 0.3f);
  EXPECT_GE(path.minCoeff(), -1e-3f);
}

TEST(Dominance, RefusesASpaceWithoutTrainingFramesAndBadOptions) {
  EXPECT_FALSE(LearnDominance(Space()));
  DominanceOptions bad;
  bad.rates.clear();
  EXPECT_FALSE(LearnDominance(MadeByDominance().space, bad));
}

}  // namespace
}  // namespace articula::synth
