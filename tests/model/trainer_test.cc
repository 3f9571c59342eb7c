// The trainer (pipeline/model/trainer.h) and the viseme space file
// (pipeline/model/viseme_space_file.h) on a registered sequence written
// here with known shapes: a 2 cm-wide jaw field under the mouth and a
// larger eyelid field, moved independently. The mouth weighting keeps the
// lids out of the leading component, plain PCA lets them lead; frames
// outside speech and incomplete frames are counted and left out; the file
// reads back as written, and foreign or corrupt files get one clear error.
#include "pipeline/model/trainer.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "pipeline/model/viseme_space_file.h"
#include "tests/support/synthetic_registered.h"

namespace articula::model {
namespace {

namespace fs = std::filesystem;

fs::path Scratch(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("articula_trainer_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// A 21 x 26 grid of vertices 4 mm apart, x in [-40, 40], y in [-40, 60]
// (y down: eyes at -20, mouth at 40), on the plane z = 500, with mouth
// markers ringing (0, 40): upper lip, lower lip, corners.
struct Face : testing::GridFace {
  Face() : GridFace(21, 26, 4, -40, -40, 500) { mouth_markers = {{0, 36}, {0, 44}, {-16, 40}, {16, 40}}; }
  // The jaw moves the lower face down (y), the lids move the eye band in z.
  bool InJaw(size_t i) const { return y(i) > 40; }
  bool InEyes(size_t i) const { return y(i) > -30 && y(i) < -10 && std::abs(x(i)) > 8; }
};

struct Truth {
  double jaw = 0, blink = 0;
  bool labelled = true;
  int missing = 0;  // vertices without surface
};

void WriteRegistered(const fs::path& path, const Face& face, const std::vector<Truth>& frames) {
  const Status s = testing::WriteSyntheticRegistered(
      path.string(), face, frames.size(),
      [&](size_t f, std::vector<float>* shape, std::vector<uint8_t>* valid, std::string* texture) {
        for (size_t i = 0; i < face.count(); ++i) {
          if (face.InJaw(i)) {
            (*shape)[3 * i + 1] += static_cast<float>(frames[f].jaw * (face.y(i) - 40) / 20);
            (*texture)[i] = static_cast<char>(100 + std::lround(4 * frames[f].jaw));
          }
          if (face.InEyes(i)) (*shape)[3 * i + 2] += static_cast<float>(frames[f].blink);
        }
        for (int k = 0; k < frames[f].missing; ++k) {
          (*valid)[static_cast<size_t>(k)] = 0;
          (*shape)[3 * static_cast<size_t>(k)] = std::nanf("");
        }
      });
  ASSERT_TRUE(s) << s.message();
}

// 400 frames: jaw 0..10 mm, blink 0..12 mm, independent.
std::vector<Truth> Script() {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> jaw(0, 10), blink(0, 12);
  std::vector<Truth> t(400);
  for (Truth& f : t) {
    f.jaw = jaw(rng);
    f.blink = blink(rng);
  }
  return t;
}

// Phones by jaw: open frames "AA", closed "M"; each run of 4 frames one occurrence.
SessionLabels Labels(const std::vector<Truth>& frames) {
  SessionLabels l;
  for (size_t f = 0; f < frames.size(); ++f)
    if (frames[f].labelled)
      l[f] = {frames[f].jaw > 5 ? "AA" : "M", frames[f].jaw > 5 ? "AA" : "M", static_cast<uint32_t>(f / 4)};
  return l;
}

// The share of the first components' variance (unweighted, in full
// dimension) that lies on the eye band.
double EyeShare(const VisemeSpace& s, const Face& face, int first) {
  double eye = 0, all = 0;
  for (int j = 0; j < first && j < s.components(); ++j)
    for (size_t i = 0; i < s.vertices.size(); ++i) {
      const double e = s.shape.variance[j] * s.shape.components.col(j).segment<3>(static_cast<Eigen::Index>(3 * i)).squaredNorm();
      all += e;
      if (face.InEyes(s.vertices[i])) eye += e;
    }
  return eye / all;
}

TEST(Trainer, MouthWeightingKeepsTheBlinkOutAndPlainPcaDoesNot) {
  const fs::path dir = Scratch("blink");
  const Face face;
  const std::vector<Truth> frames = Script();
  WriteRegistered(dir / "r.mcap", face, frames);
  const std::vector<SessionLabels> labels = {Labels(frames)};
  TrainOptions o;
  o.pca.components = 2;
  o.pca_every = 2;
  TrainCounts counts;
  auto mouth = TrainVisemeSpace({{(dir / "r.mcap").string(), {0}}}, labels, o, &counts);
  ASSERT_TRUE(mouth) << mouth.message();
  EXPECT_EQ(counts.used, 400u);
  EXPECT_EQ(counts.pca_samples, 200u);
  EXPECT_EQ(mouth->vertices.size(), face.count());
  // The lids sit 60 mm from the mouth: floor^2 = 0.0025 of their variance
  // counts, so the first component is the jaw's. What of the lids it still
  // carries is their chance correlation with the jaw over 200 samples
  // (r^2 ~ 1/200) times their energy relative to the jaw's (~3.8): ~2%.
  const double mouth_share = EyeShare(*mouth, face, 1);
  o.weights = "none";
  auto plain = TrainVisemeSpace({{(dir / "r.mcap").string(), {0}}}, labels, o, &counts);
  ASSERT_TRUE(plain) << plain.message();
  const double plain_share = EyeShare(*plain, face, 1);
  // Plain: the lids' field (120 vertices, variance 12 mm^2 each: 1440)
  // outweighs the jaw's (105 vertices, sum of (dy/20)^2 = 2.2 per column of
  // 21, times variance 8.3: 383), so it leads.
  EXPECT_LT(mouth_share, 0.1);  // measured 0.05: the weighted direction also tilts toward the lids a little
  EXPECT_GT(plain_share, 0.8);
  std::printf("eye share of component 1: %.4f mouth-weighted, %.4f plain\n", mouth_share, plain_share);
  // The mouth weights: 1 at the lips, the floor at the eyes.
  EXPECT_NEAR(mouth->vertex_weights[static_cast<size_t>(20 * 21 + 10)], 1.0, 1e-6);  // (0, 40)
  EXPECT_NEAR(mouth->vertex_weights[static_cast<size_t>(5 * 21 + 2)], 0.05, 1e-3);   // (-32, -20)
  // The lip gap: upper lip (0, 36) and lower lip (0, 44) vertices found;
  // the lower lip moves 0.2 jaw down, so the gap follows jaw / 5.
  ASSERT_TRUE(mouth->lips.found());
  for (const SpaceFrame& f : mouth->frames)
    ASSERT_NEAR(f.lip_gap_mm, frames[f.frame_index].jaw * 0.2, 1e-3) << f.frame_index;
}

TEST(Trainer, FramesOutsideSpeechAndIncompleteFramesAreCountedAndLeftOut) {
  const fs::path dir = Scratch("counts");
  const Face face;
  std::vector<Truth> frames = Script();
  for (size_t f = 0; f < 30; ++f) frames[f].labelled = false;
  for (size_t f = 100; f < 110; ++f) frames[f].missing = 20;     // 20 of 546: over 1%
  for (size_t f = 200; f < 205; ++f) frames[f].missing = 3;      // under 1%: kept, filled
  WriteRegistered(dir / "r.mcap", face, frames);
  TrainOptions o;
  o.pca.components = 3;
  TrainCounts counts;
  auto s = TrainVisemeSpace({{(dir / "r.mcap").string(), {0}}}, {Labels(frames)}, o, &counts);
  ASSERT_TRUE(s) << s.message();
  EXPECT_EQ(counts.registered, 400u);
  EXPECT_EQ(counts.outside_speech, 30u);
  EXPECT_EQ(counts.incomplete, 10u);
  EXPECT_EQ(counts.used, 360u);
  EXPECT_EQ(counts.missing_vertices, 15u);
  EXPECT_EQ(counts.registered_per_session, std::vector<uint64_t>{400});
  for (const SpaceFrame& f : s->frames) {
    EXPECT_GE(f.frame_index, 30u);
    EXPECT_FALSE(f.frame_index >= 100 && f.frame_index < 110);
  }
  // Two phones: AA and M, every frame in one of them.
  ASSERT_EQ(s->clusters.size(), 2u);
  EXPECT_EQ(s->clusters[0].frames + s->clusters[1].frames, 360);
}

TEST(VisemeSpaceFile, ReadsBackAsWritten) {
  const fs::path dir = Scratch("file");
  const Face face;
  const std::vector<Truth> frames = Script();
  WriteRegistered(dir / "r.mcap", face, frames);
  TrainOptions o;
  o.pca.components = 4;
  o.texture = true;
  TrainCounts counts;
  auto s = TrainVisemeSpace({{(dir / "r.mcap").string(), {0}}}, {Labels(frames)}, o, &counts);
  ASSERT_TRUE(s) << s.message();
  s->sessions = {"synthetic.mcap"};
  s->provenance["created"] = "2026-12-22T00:00:00Z";
  ASSERT_TRUE(WriteVisemeSpace(*s, (dir / "space.mcap").string()));
  auto r = ReadVisemeSpace((dir / "space.mcap").string());
  ASSERT_TRUE(r) << r.message();
  EXPECT_EQ(r->vertices, s->vertices);
  EXPECT_EQ(r->faces, s->faces);
  EXPECT_EQ(r->vertex_weights, s->vertex_weights);
  EXPECT_EQ(r->shape.mean, s->shape.mean);
  EXPECT_EQ(r->shape.components, s->shape.components);
  EXPECT_EQ(r->shape.dual, s->shape.dual);
  EXPECT_EQ(r->shape.variance, s->shape.variance);
  EXPECT_EQ(r->plain_variance_share, s->plain_variance_share);
  ASSERT_TRUE(r->texture.has_value());
  EXPECT_EQ(r->texture->components, s->texture->components);
  ASSERT_EQ(r->clusters.size(), s->clusters.size());
  for (size_t c = 0; c < r->clusters.size(); ++c) {
    EXPECT_EQ(r->clusters[c].phone, s->clusters[c].phone);
    EXPECT_EQ(r->clusters[c].core_mean, s->clusters[c].core_mean);
    EXPECT_EQ(r->clusters[c].covariance, s->clusters[c].covariance);
  }
  EXPECT_EQ(r->cluster_visemes, s->cluster_visemes);
  ASSERT_EQ(r->frames.size(), s->frames.size());
  EXPECT_EQ(r->frames[7].coordinates, s->frames[7].coordinates);
  EXPECT_EQ(r->sessions, s->sessions);
  EXPECT_EQ(r->provenance.at("created"), "2026-12-22T00:00:00Z");
  EXPECT_EQ(r->lips.upper, s->lips.upper);
  EXPECT_NEAR(r->lips.reference_distance_mm, s->lips.reference_distance_mm, 1e-9);
  // A frame's nearest cluster is its own phone's, for a clearly open or closed jaw.
  for (const SpaceFrame& f : r->frames) {
    const double jaw = frames[f.frame_index].jaw;
    if (jaw > 2.5 && jaw < 7.5) continue;
    const NearestPhone near = NearestCluster(*r, f.coordinates);
    ASSERT_GE(near.cluster, 0);
    EXPECT_EQ(r->clusters[static_cast<size_t>(near.cluster)].phone, jaw > 5 ? "AA" : "M") << f.frame_index;
  }
}

TEST(VisemeSpaceFile, ForeignAndCorruptFilesGetOneClearError) {
  const fs::path dir = Scratch("bad");
  const Face face;
  WriteRegistered(dir / "r.mcap", face, Script());
  auto foreign = ReadVisemeSpace((dir / "r.mcap").string());
  ASSERT_FALSE(foreign);
  EXPECT_NE(foreign.message().find("not a viseme space"), std::string::npos) << foreign.message();
  { std::ofstream(dir / "text.mcap") << "hello"; }
  auto text = ReadVisemeSpace((dir / "text.mcap").string());
  ASSERT_FALSE(text);
  EXPECT_NE(text.message().find("text.mcap"), std::string::npos) << text.message();
  // A whole space cut in half.
  const std::vector<Truth> frames = Script();
  TrainOptions o;
  o.pca.components = 2;
  TrainCounts counts;
  auto s = TrainVisemeSpace({{(dir / "r.mcap").string(), {0}}}, {Labels(frames)}, o, &counts);
  ASSERT_TRUE(s) << s.message();
  ASSERT_TRUE(WriteVisemeSpace(*s, (dir / "space.mcap").string()));
  fs::resize_file(dir / "space.mcap", fs::file_size(dir / "space.mcap") / 2);
  auto cut = ReadVisemeSpace((dir / "space.mcap").string());
  ASSERT_FALSE(cut);
  EXPECT_NE(cut.message().find("space.mcap"), std::string::npos) << cut.message();
  // Training on something that is not a registered sequence.
  auto bad = TrainVisemeSpace({{(dir / "space.mcap").string(), {0}}}, {Labels(frames)}, o, &counts);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.message().find("space.mcap"), std::string::npos) << bad.message();
  // Two files registered to different references.
  Face other;
  other.vertices[0] += 1;
  WriteRegistered(dir / "other.mcap", other, frames);
  auto mixed = TrainVisemeSpace({{(dir / "r.mcap").string(), {0}}, {(dir / "other.mcap").string(), {1}}},
                                {Labels(frames), Labels(frames)}, o, &counts);
  ASSERT_FALSE(mixed);
  EXPECT_NE(mixed.message().find("another reference"), std::string::npos) << mixed.message();
}

}  // namespace
}  // namespace articula::model

namespace articula::model {
namespace {

// --weights FILE: one positive weight per reference vertex; all ones is plain PCA.
TEST(Trainer, AWeightFileOfOnesIsPlainPcaAndABadOneIsNamed) {
  const fs::path dir = Scratch("weights");
  const Face face;
  const std::vector<Truth> frames = Script();
  WriteRegistered(dir / "r.mcap", face, frames);
  {
    std::ofstream w(dir / "ones.txt");
    w << "# one per reference vertex\n";
    for (size_t i = 0; i < face.count(); ++i) w << "1" << (i % 10 == 9 ? "\n" : " ");
  }
  TrainOptions o;
  o.pca.components = 3;
  TrainCounts counts;
  o.weights = "none";
  auto plain = TrainVisemeSpace({{(dir / "r.mcap").string(), {0}}}, {Labels(frames)}, o, &counts);
  ASSERT_TRUE(plain) << plain.message();
  o.weights = (dir / "ones.txt").string();
  auto ones = TrainVisemeSpace({{(dir / "r.mcap").string(), {0}}}, {Labels(frames)}, o, &counts);
  ASSERT_TRUE(ones) << ones.message();
  ASSERT_EQ(ones->shape.variance.size(), plain->shape.variance.size());
  ASSERT_GE(plain->shape.variance.size(), 1);
  for (Eigen::Index j = 0; j < plain->shape.variance.size(); ++j)
    EXPECT_NEAR(ones->shape.variance[j], plain->shape.variance[j], 1e-6 * plain->shape.variance[0]);
  { std::ofstream(dir / "short.txt") << "1 1 1\n"; }
  o.weights = (dir / "short.txt").string();
  auto short_file = TrainVisemeSpace({{(dir / "r.mcap").string(), {0}}}, {Labels(frames)}, o, &counts);
  ASSERT_FALSE(short_file);
  EXPECT_NE(short_file.message().find("short.txt: 3 weights, expected one per reference vertex (546)"), std::string::npos)
      << short_file.message();
  { std::ofstream(dir / "zero.txt") << "1 1\n0 1\n"; }
  o.weights = (dir / "zero.txt").string();
  auto zero = TrainVisemeSpace({{(dir / "r.mcap").string(), {0}}}, {Labels(frames)}, o, &counts);
  ASSERT_FALSE(zero);
  EXPECT_NE(zero.message().find("zero.txt line 2: '0' is not a positive number"), std::string::npos) << zero.message();
}

}  // namespace
}  // namespace articula::model
