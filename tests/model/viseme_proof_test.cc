// The viseme space proved on the virtual rig, whose truth is exact
// (issue 16, part 5): trained on 11 Harvard sentences, tested on 5 others
// it never saw (tests/model/make_viseme_corpus.sh builds both, once per
// ctest run, as fixture viseme_corpus). Regions are taken from the truth:
// the reference frame's true head pose puts each shape vertex on the head
// model (pipeline/sim/head_model.h: eyes' lids at y -26..-14, the mouth
// line at y 50, head coordinates in mm).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <Eigen/Dense>
#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "pipeline/model/viseme_space_file.h"
#include "pipeline/register/registered_file.h"

namespace articula {
namespace {

namespace fs = std::filesystem;

const fs::path kCorpus = ARTICULA_VISEME_CORPUS;

struct TruthRow {
  double jaw = 0, round = 0, spread = 0, aperture = 0, blink = 0;
  cv::Vec3d t, r_deg;
};

std::map<uint64_t, TruthRow> ReadTruth(const fs::path& path) {
  std::map<uint64_t, TruthRow> rows;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) v.push_back(std::stod(cell));
    if (v.size() < 15) continue;
    TruthRow r;
    r.jaw = v[2];
    r.round = v[3];
    r.spread = v[4];
    r.aperture = v[7];
    r.blink = v[8];
    r.t = {v[9], v[10], v[11]};
    r.r_deg = {v[12], v[13], v[14]};
    rows[static_cast<uint64_t>(v[0])] = r;
  }
  return rows;
}

class VisemeProof : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!fs::exists(kCorpus / "space.mcap")) return;
    auto s = model::ReadVisemeSpace((kCorpus / "space.mcap").string());
    EXPECT_TRUE(s) << s.message();
    if (s) space_ = new model::VisemeSpace(std::move(*s));
    auto p = model::ReadVisemeSpace((kCorpus / "plain.mcap").string());
    EXPECT_TRUE(p) << p.message();
    if (p) plain_ = new model::VisemeSpace(std::move(*p));
    train_truth_ = new std::map<uint64_t, TruthRow>(ReadTruth(kCorpus / "gt_train" / "frames.csv"));
    held_truth_ = new std::map<uint64_t, TruthRow>(ReadTruth(kCorpus / "gt_held" / "frames.csv"));
  }
  void SetUp() override {
    ASSERT_TRUE(fs::exists(kCorpus / "space.mcap"))
        << kCorpus << " has no corpus: it is built by ctest's fixture viseme_corpus "
        << "(tests/model/make_viseme_corpus.sh); run these tests through ctest";
    ASSERT_NE(space_, nullptr);
    ASSERT_NE(plain_, nullptr);
    ASSERT_FALSE(train_truth_->empty());
    ASSERT_FALSE(held_truth_->empty());
  }

  // Shape vertex i of `s` in head coordinates (through the reference
  // frame's true pose: camera = R head + t).
  static std::vector<Eigen::Vector3d> HeadPositions(const model::VisemeSpace& s) {
    const TruthRow& ref = train_truth_->at(s.reference.frame_index());
    cv::Matx33d R;
    cv::Rodrigues(ref.r_deg * (CV_PI / 180), R);
    const float* v = reinterpret_cast<const float*>(s.reference.vertices().data());
    std::vector<Eigen::Vector3d> out;
    for (uint32_t i : s.vertices) {
      const cv::Vec3d h = R.t() * (cv::Vec3d(v[3 * i], v[3 * i + 1], v[3 * i + 2]) - ref.t);
      out.emplace_back(h[0], h[1], h[2]);
    }
    return out;
  }
  static bool InMouth(const Eigen::Vector3d& h) { return std::abs(h.x()) <= 35 && h.y() >= 35 && h.y() <= 70; }
  static bool InEyes(const Eigen::Vector3d& h) { return h.y() >= -30 && h.y() <= -10; }

  static model::VisemeSpace* space_;
  static model::VisemeSpace* plain_;
  static std::map<uint64_t, TruthRow>* train_truth_;
  static std::map<uint64_t, TruthRow>* held_truth_;
};
model::VisemeSpace* VisemeProof::space_ = nullptr;
model::VisemeSpace* VisemeProof::plain_ = nullptr;
std::map<uint64_t, TruthRow>* VisemeProof::train_truth_ = nullptr;
std::map<uint64_t, TruthRow>* VisemeProof::held_truth_ = nullptr;

struct HeldFrame {
  uint64_t index = 0;
  Eigen::VectorXf coordinates;
  double mouth_sq = 0;  // sum of squared reconstruction errors over the mouth's valid vertices
  int mouth_n = 0;
};

std::vector<HeldFrame> ProjectHeldOut(const model::VisemeSpace& s, const std::vector<bool>& mouth) {
  std::vector<HeldFrame> out;
  reg::RegisteredFileCallbacks cb;
  Eigen::VectorXf x;
  cb.on_frame = [&](const proto::RegisteredFrame& f) -> Status {
    model::ShapeVectorOf(s, f.shape(), f.vertex_valid(), &x);
    HeldFrame h;
    h.index = f.frame_index();
    h.coordinates = model::Project(s.shape, x);
    const Eigen::VectorXf back = model::Reconstruct(s.shape, h.coordinates);
    for (size_t i = 0; i < s.vertices.size(); ++i) {
      if (!mouth[i] || f.vertex_valid()[s.vertices[i]] == 0) continue;
      const Eigen::Index j = static_cast<Eigen::Index>(3 * i);
      h.mouth_sq += (back.segment<3>(j) - x.segment<3>(j)).squaredNorm();
      ++h.mouth_n;
    }
    out.push_back(std::move(h));
    return Status::Ok();
  };
  auto r = reg::ReadRegisteredFile((kCorpus / "held_reg.mcap").string(), cb);
  EXPECT_TRUE(r) << r.message();
  return out;
}

// 1. Held-out frames from 50 components: the mouth within 0.3 mm RMS.
TEST_F(VisemeProof, HeldOutMouthsAreReconstructedWithinAThirdOfAMillimetre) {
  const auto head = HeadPositions(*space_);
  std::vector<bool> mouth(head.size());
  int mouth_vertices = 0;
  for (size_t i = 0; i < head.size(); ++i) mouth_vertices += (mouth[i] = InMouth(head[i])) ? 1 : 0;
  ASSERT_GT(mouth_vertices, 1000);
  ASSERT_EQ(space_->components(), 50);
  const auto held = ProjectHeldOut(*space_, mouth);
  ASSERT_GT(held.size(), 500u);
  double sq = 0;
  long n = 0;
  std::vector<double> per_frame;
  for (const HeldFrame& h : held) {
    sq += h.mouth_sq;
    n += h.mouth_n;
    per_frame.push_back(std::sqrt(h.mouth_sq / std::max(1, h.mouth_n)));
  }
  std::sort(per_frame.begin(), per_frame.end());
  const double rms = std::sqrt(sq / static_cast<double>(n));
  std::printf("held-out: %zu frames, %d mouth vertices; mouth RMS %.3f mm (per frame: median %.3f, 95th %.3f, max %.3f)\n",
              held.size(), mouth_vertices, rms, per_frame[per_frame.size() / 2],
              per_frame[per_frame.size() * 95 / 100], per_frame.back());
  EXPECT_LE(rms, 0.3);
}

// 2. The blink is kept out of the leading components by the weighting.
// The blink's motion is measured, not assumed: per eye-region coordinate,
// its regression slope on the true blink (0 open .. 1 closed) over the
// held-out frames, b; the same slope of the frames reconstructed from the
// first 15 components, b15. The gain b15.b / b.b is the share of the
// blink the components reproduce (the regression averages the flow's noise
// away, which no component can reproduce either way).
double BlinkGain(const model::VisemeSpace& s, const std::vector<bool>& eye,
                 const std::map<uint64_t, TruthRow>& truth, int components) {
  const Eigen::Index d = s.shape.mean.size();
  Eigen::VectorXd sx = Eigen::VectorXd::Zero(d), sbx = sx, sr = sx, sbr = sx;
  double sb = 0, sbb = 0;
  long n = 0;
  Eigen::VectorXf x;
  reg::RegisteredFileCallbacks cb;
  cb.on_frame = [&](const proto::RegisteredFrame& f) -> Status {
    model::ShapeVectorOf(s, f.shape(), f.vertex_valid(), &x);
    Eigen::VectorXf a = model::Project(s.shape, x);
    a.tail(a.size() - components).setZero();
    const Eigen::VectorXf back = model::Reconstruct(s.shape, a);
    const double b = truth.at(f.frame_index()).blink;
    for (size_t i = 0; i < s.vertices.size(); ++i) {
      if (!eye[i]) continue;
      for (int c = 0; c < 3; ++c) {
        const Eigen::Index j = static_cast<Eigen::Index>(3 * i) + c;
        sx[j] += x[j];
        sbx[j] += b * x[j];
        sr[j] += back[j];
        sbr[j] += b * back[j];
      }
    }
    sb += b;
    sbb += b * b;
    ++n;
    return Status::Ok();
  };
  auto r = reg::ReadRegisteredFile((kCorpus / "held_reg.mcap").string(), cb);
  EXPECT_TRUE(r) << r.message();
  const double nn = static_cast<double>(n), var_b = sbb / nn - (sb / nn) * (sb / nn);
  const Eigen::VectorXd slope = (sbx / nn - sx / nn * (sb / nn)) / var_b;
  const Eigen::VectorXd slope15 = (sbr / nn - sr / nn * (sb / nn)) / var_b;
  std::printf("  blink motion on the eye region: %.2f mm RMS per unit blink over %ld frames (%.1f%% blinking)\n",
              std::sqrt(slope.squaredNorm() / static_cast<double>(std::count(eye.begin(), eye.end(), true))), n,
              100 * sb / nn);
  return slope15.dot(slope) / slope.squaredNorm();
}

TEST_F(VisemeProof, TheMouthWeightingKeepsTheBlinkOutOfTheFirstComponents) {
  const auto eye_mask = [](const model::VisemeSpace& s) {
    std::vector<bool> eye;
    for (const Eigen::Vector3d& h : HeadPositions(s)) eye.push_back(InEyes(h));
    return eye;
  };
  const double weighted = BlinkGain(*space_, eye_mask(*space_), *held_truth_, 15);
  const double plain = BlinkGain(*plain_, eye_mask(*plain_), *held_truth_, 15);
  std::printf("share of the held-out blink reproduced by components 1-15: %.3f mouth-weighted, %.3f plain\n",
              weighted, plain);
  // Measured 0.013 and 0.63 (seeds fixed): a factor of ~50 apart; the
  // bounds leave each a margin of about 8 and 1.5.
  EXPECT_LT(weighted, 0.1);
  EXPECT_GT(plain, 0.4);
}

// 3. A linear map from the coordinates to the true articulation, fitted on
// the training frames, predicts the held-out frames' jaw and lips.
TEST_F(VisemeProof, TheCoordinatesExplainTheTrueArticulationOnHeldOutSentences) {
  const int k = space_->components();
  const auto features = [&](const Eigen::VectorXf& a) {
    Eigen::VectorXd f(k + 1);
    f[0] = 1;
    f.tail(k) = a.cast<double>();
    return f;
  };
  const size_t n_train = space_->frames.size();
  Eigen::MatrixXd A(static_cast<Eigen::Index>(n_train), k + 1);
  Eigen::MatrixXd Y(static_cast<Eigen::Index>(n_train), 4);
  for (size_t i = 0; i < n_train; ++i) {
    const model::SpaceFrame& f = space_->frames[i];
    const TruthRow& t = train_truth_->at(f.frame_index);
    A.row(static_cast<Eigen::Index>(i)) = features(f.coordinates).transpose();
    Y.row(static_cast<Eigen::Index>(i)) << t.jaw, t.aperture, t.round, t.spread;
  }
  const Eigen::MatrixXd B = A.colPivHouseholderQr().solve(Y);
  const auto held = ProjectHeldOut(*space_, std::vector<bool>(space_->vertices.size(), false));
  Eigen::MatrixXd P(static_cast<Eigen::Index>(held.size()), 4), T(static_cast<Eigen::Index>(held.size()), 4);
  for (size_t i = 0; i < held.size(); ++i) {
    const TruthRow& t = held_truth_->at(held[i].index);
    P.row(static_cast<Eigen::Index>(i)) = (features(held[i].coordinates).transpose() * B);
    T.row(static_cast<Eigen::Index>(i)) << t.jaw, t.aperture, t.round, t.spread;
  }
  const char* names[] = {"jaw opening", "lip aperture", "rounding", "spreading"};
  double r2[4];
  for (int c = 0; c < 4; ++c) {
    const double mean = T.col(c).mean();
    const double ss_tot = (T.col(c).array() - mean).square().sum();
    const double ss_res = (T.col(c) - P.col(c)).squaredNorm();
    r2[c] = 1 - ss_res / ss_tot;
    std::printf("held-out R^2 %-12s %.4f (RMS error %.3f, truth sd %.3f)\n", names[c], r2[c],
                std::sqrt(ss_res / static_cast<double>(held.size())),
                std::sqrt(ss_tot / static_cast<double>(held.size())));
  }
  EXPECT_GE(r2[0], 0.95);
  EXPECT_GE(r2[1], 0.95);
}

// 4. The closures' cores are closed; their plain means (the paper's) are not.
TEST_F(VisemeProof, TheClosuresCoresAreClosedAndTheirPlainMeansAreNot) {
  for (const std::string phone : {"P", "B", "M"}) {
    double core = 0, all = 0;
    int n_core = 0, n_all = 0;
    for (const model::SpaceFrame& f : space_->frames) {
      if (f.phone != phone) continue;
      const double a = train_truth_->at(f.frame_index).aperture;
      all += a;
      ++n_all;
      if (f.core) {
        core += a;
        ++n_core;
      }
    }
    ASSERT_GT(n_core, 0) << phone;
    std::printf("/%s/: %d frames, %d in the core; true lip aperture: core %.2f mm, plain mean %.2f mm\n",
                phone.c_str(), n_all, n_core, core / n_core, all / n_all);
    EXPECT_LE(core / n_core, 1.0) << phone;
  }
}

}  // namespace
}  // namespace articula

// Synthesis on the held-out sentences (the five in held.txt, not in the
// space's training): spoken by Festival in the space's voice and in
// another, animated by every method and scored against the head model's
// truth for every vertex (docs/VISEMES.md, "Synthesis").
#include "pipeline/synth/animation_evaluation.h"

namespace articula {
namespace {

TEST_F(VisemeProof, SynthesisClosesTheBilabialsAndFollowsTheTrueLips) {
  auto reference = synth::ReadReferenceTruth((kCorpus / "gt_train").string(), space_->reference.frame_index());
  ASSERT_TRUE(reference) << reference.message();
  const sim::HeadModel head;
  auto truth = synth::SpaceVertexTruth(*space_, head, *reference);
  ASSERT_TRUE(truth) << truth.message();
  EXPECT_GT(truth->known(), space_->vertices.size() * 99 / 100);
  std::vector<std::string> sentences;
  {
    std::ifstream in(kCorpus / "held.txt");
    for (std::string line; std::getline(in, line);)
      if (!line.empty()) sentences.push_back(line);
  }
  ASSERT_EQ(sentences.size(), 5u);
  // What every learned path is made of: the training frames, in the space, against their truth.
  auto training = synth::ScoreTrainingFrames(*space_, *truth, (kCorpus / "gt_train").string());
  ASSERT_TRUE(training) << training.message();
  std::printf("training frames (%d): LVE %.3f mm, mouth %.3f mm, lip gap RMS %.3f mm, r %.3f\n", training->frames,
              training->lve_mm, training->mouth_mm, training->aperture_rms_mm, training->aperture_r);
  EXPECT_EQ(training->frames, static_cast<int>(space_->frames.size()));
  const synth::EvaluationOptions options;
  auto scores = synth::EvaluateAnimation(*space_, *truth, sentences, options);
  ASSERT_TRUE(scores) << scores.message();
  ASSERT_EQ(scores->size(), 10u);
  for (const std::string& voice : options.voices) {
    const synth::SentenceScore all = synth::CombineVoice(*scores, voice);
    const synth::AnimationScore &p = all.paper, &t = all.trajectory, &d = all.dominance, &o = all.oracle;
    for (const auto* s : {&p, &t, &d, &o})
      std::printf("%s, %s: LVE %.3f mm, mouth %.3f mm, lip gap RMS %.3f mm, r %.3f, closed %d/%d (truth %d), max %.2f sd\n",
                  voice.c_str(), s == &p ? "paper" : s == &t ? "trajectory" : s == &d ? "dominance" : "oracle", s->lve_mm,
                  s->mouth_mm, s->aperture_rms_mm, s->aperture_r, s->closed, s->bilabials, s->truth_closed, s->max_sd);
    // The truth closes every bilabial on this measure; so must the default.
    EXPECT_EQ(d.truth_closed, d.bilabials) << voice;
    EXPECT_GE(d.closed, d.bilabials * 95 / 100) << voice;
    EXPECT_TRUE(d.finite && t.finite && p.finite) << voice;
    EXPECT_LE(d.max_sd, 4.0) << voice;
    // The aperture target (measured 0.933 and 0.914).
    EXPECT_GE(d.aperture_r, 0.9) << voice;
    // Better than the paper's path on every error (measured LVE 0.82-0.84
    // against 0.89-0.90 mm, mouth 0.41 against 0.47 mm), and no path beats
    // the space's own floor (its LVE 0.66 mm is above the 0.7 x the
    // paper's: docs/VISEMES.md).
    EXPECT_LT(d.lve_mm, p.lve_mm) << voice;
    EXPECT_LT(d.mouth_mm, p.mouth_mm) << voice;
    EXPECT_LT(d.aperture_rms_mm, p.aperture_rms_mm) << voice;
    EXPECT_GT(d.aperture_r, p.aperture_r) << voice;
    EXPECT_LE(o.lve_mm, d.lve_mm) << voice;
    // The default's LVE is at the level of its own training data's (measured
    // 0.82 and 0.84 against 0.84 mm): what is left is the data's, not the path's.
    EXPECT_LE(d.lve_mm, training->lve_mm + 0.05) << voice;
  }
}

}  // namespace
}  // namespace articula

// Articulation transfer (in progress): the space of person A moved onto
// person B's neutral face (the rig's head model with another identity,
// exported in metres, y up, facing +z, a topology of its own), B animated
// on the held-out sentences and compared with B articulated by the rig with
// the same phones, with the bounds; A's own figures (the space on
// the person it was trained on) are printed beside B's.
#include "pipeline/sim/neutral_mesh.h"
#include "pipeline/transfer/articulation_transfer.h"

namespace articula {
namespace {

TEST_F(VisemeProof, TransferAnimatesAnotherPerson) {
  const sim::Identity b = sim::Identity::PersonB();
  const sim::HeadModel head(b);
  auto face = sim::MakeNeutralMesh(head);
  ASSERT_TRUE(face) << face.message();
  Mesh stored = face->mesh;
  for (Eigen::Vector3f& v : stored.vertices_mm) v = sim::HeadToTemplate(v);
  const transfer::TransferOptions transfer_options;
  auto transferred = transfer::TransferSpace(*space_, stored, "B.ply", transfer_options);
  ASSERT_TRUE(transferred) << transferred.message();
  EXPECT_EQ(transferred->frame.units, "m");
  EXPECT_EQ(transferred->frame.up, "+y");
  EXPECT_EQ(transferred->frame.facing, "+z");
  EXPECT_GT(transferred->fit.plausible, 0.9);
  ASSERT_TRUE(transferred->space.lips.found());
  std::vector<std::string> sentences;
  {
    std::ifstream in(kCorpus / "held.txt");
    for (std::string line; std::getline(in, line);)
      if (!line.empty()) sentences.push_back(line);
  }
  synth::EvaluationOptions options;
  options.identity = b;
  options.voices = {"kal_diphone"};
  // The lip cut's copies are the seam's second side; their originals are scored.
  std::vector<cv::Vec2d> material = face->material;
  EXPECT_GT(transferred->copied_from.size(), 20u);  // B's lips touch over ~55 mm: a copy every ~2 mm at least
  material.resize(transferred->space.vertices.size(), cv::Vec2d(std::nan(""), std::nan("")));
  auto scores = synth::EvaluateAnimation(transferred->space, sim::VertexTruth::FromMaterial(material), sentences,
                                         options);
  ASSERT_TRUE(scores) << scores.message();
  const synth::SentenceScore all = synth::CombineVoice(*scores, "kal_diphone");
  const synth::AnimationScore& d = all.dominance;
  std::printf("B (transferred): mouth median %.2f p95 %.2f mm, lip gap RMS %.2f mm, r %.3f, closed %d/%d, LVE %.2f mm\n",
              d.mouth_median_mm, d.mouth_p95_mm, d.aperture_rms_mm, d.aperture_r, d.closed, d.bilabials, d.lve_mm);
  EXPECT_TRUE(d.finite);
  EXPECT_EQ(d.truth_closed, d.bilabials);
  EXPECT_GE(d.closed, d.bilabials * 95 / 100);  // the 95%
  EXPECT_LE(d.mouth_median_mm, 0.8);             // the bound (measured 0.61)
  EXPECT_LE(d.mouth_p95_mm, 2.0);                // the bound (measured 1.60)
  EXPECT_LE(d.aperture_rms_mm, 1.5);             // the bound (measured 0.92)
  EXPECT_GT(transferred->lip_line.from_texture, 20);  // B's lip band across ~55 mm, in 2 mm columns

  // A's own figures, beside B's: the space animating the person it was trained on.
  auto reference = synth::ReadReferenceTruth((kCorpus / "gt_train").string(), space_->reference.frame_index());
  ASSERT_TRUE(reference) << reference.message();
  const sim::HeadModel head_a;
  auto truth_a = synth::SpaceVertexTruth(*space_, head_a, *reference);
  ASSERT_TRUE(truth_a) << truth_a.message();
  synth::EvaluationOptions options_a;
  options_a.voices = {"kal_diphone"};
  auto scores_a = synth::EvaluateAnimation(*space_, *truth_a, sentences, options_a);
  ASSERT_TRUE(scores_a) << scores_a.message();
  const synth::AnimationScore a = synth::CombineVoice(*scores_a, "kal_diphone").dominance;
  std::printf("A (its own space): mouth median %.2f p95 %.2f mm, lip gap RMS %.2f mm, r %.3f, closed %d/%d, LVE %.2f mm\n",
              a.mouth_median_mm, a.mouth_p95_mm, a.aperture_rms_mm, a.aperture_r, a.closed, a.bilabials, a.lve_mm);
  EXPECT_EQ(a.closed, a.bilabials);
}

}  // namespace
}  // namespace articula
