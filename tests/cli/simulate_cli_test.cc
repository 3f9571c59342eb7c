// `articula simulate` as a user runs it: real Festival, real files. Same seed
// gives the same bytes; the session reads back with its frames, triggers,
// audio, transcript and rig; the ground truth has one entry per 3D frame and
// a reconstruction of the session matches it; another person's neutral face
// exports as a mesh in metres with its material points; bad input leaves
// nothing.
#include <cmath>
#include <cstring>
#include <fstream>

#include <gtest/gtest.h>

#include "pipeline/io/npy.h"
#include "pipeline/io/pcd.h"
#include "pipeline/io/ply.h"
#include "pipeline/io/session.h"
#include "tests/support/cli_runner.h"
#include "tests/support/test_data.h"

namespace articula {
namespace {

namespace fs = std::filesystem;
using ::articula::testing::RunCli;
using ::articula::testing::Slurp;

constexpr const char* kText = "--text 'Glue the sheet to the dark blue background.'";

fs::path Scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("articula_simulate_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// The dtype and shape in an .npy header, and the data size that follows.
struct Npy {
  std::string header;
  size_t data_bytes = 0;
};
Npy ReadNpy(const fs::path& p) {
  const std::string bytes = Slurp(p);
  Npy n;
  if (bytes.size() < 10 || bytes.compare(0, 6, "\x93NUMPY") != 0) return n;
  const size_t len = static_cast<unsigned char>(bytes[8]) | (static_cast<unsigned char>(bytes[9]) << 8);
  n.header = bytes.substr(10, len);
  n.data_bytes = bytes.size() - 10 - len;
  EXPECT_EQ((10 + len) % 64, 0u);
  return n;
}

class CountingVisitor : public io::SessionVisitor {
 public:
  void OnFrame(const CameraFrame& f) override {
    EXPECT_EQ(f.sequence, frames);
    EXPECT_EQ(f.pattern_index, static_cast<int>(frames % 5));
    EXPECT_EQ(f.sensor_time_ns, static_cast<int64_t>(frames) * 5000000);
    EXPECT_GE(f.host_time_ns - f.sensor_time_ns, 1500000);
    EXPECT_LT(f.host_time_ns - f.sensor_time_ns, 1600000);
    ++frames;
  }
  void OnTrigger(const io::TriggerEvent&) override { ++triggers; }
  void OnAudio(const io::AudioBlock& a) override {
    EXPECT_EQ(a.first_sample, samples);
    EXPECT_EQ(a.sample_rate_hz, 16000);
    samples += a.samples.size();
  }
  void OnTranscript(const io::TranscriptEntry& t) override { text += t.text; }
  uint64_t frames = 0, triggers = 0, samples = 0;
  std::string text;
};

TEST(SimulateCli, SameSeedSameBytesAndTheSessionReadsBack) {
  const fs::path dir = Scratch("seed");
  for (const char* name : {"a", "b"}) {
    const auto r = RunCli(std::string("simulate ") + kText + " --seconds 0.25 --seed 5 -o " + (dir / name).string() + ".mcap", dir);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.err.find("[simulate]   0.25 / 0.25 s  50 / 50 frames"), std::string::npos) << r.err;
  }
  const auto c = RunCli(std::string("simulate ") + kText + " --seconds 0.25 --seed 6 -o " + (dir / "c.mcap").string(), dir);
  ASSERT_EQ(c.code, 0) << c.err;
  const std::string a = Slurp(dir / "a.mcap"), b = Slurp(dir / "b.mcap"), other = Slurp(dir / "c.mcap");
  ASSERT_GT(a.size(), 5000000u);
  EXPECT_TRUE(a == b) << "same seed, different bytes";
  EXPECT_FALSE(a == other) << "another seed gave the same bytes";

  CountingVisitor v;
  auto info = io::ReadSession((dir / "a.mcap").string(), &v);
  ASSERT_TRUE(info) << info.message();
  EXPECT_TRUE(info->file.warning.empty()) << info->file.warning;
  EXPECT_EQ(v.frames, 50u);
  EXPECT_EQ(v.triggers, 50u);
  EXPECT_EQ(v.samples, 4000u);  // 0.25 s at 16 kHz
  EXPECT_EQ(v.text, "Glue the sheet to the dark blue background.");
  ASSERT_TRUE(info->has_rig);
  EXPECT_EQ(info->rig.rig_id, "virtual-rig");
  EXPECT_EQ(info->rig.codec.name, "ps3+2");
  EXPECT_EQ(info->rig.calibration.camera_size, cv::Size(640, 480));
}

TEST(SimulateCli, GroundTruthMatchesTheReconstructedSession) {
  const fs::path dir = Scratch("truth");
  const auto r = RunCli(std::string("simulate ") + kText + " --seconds 0.3 --ground-truth " + (dir / "gt").string() +
                            " -o " + (dir / "s.mcap").string(),
                        dir);
  ASSERT_EQ(r.code, 0) << r.err;
  // 0.3 s at 200 Hz: 60 frames, 12 groups of 5.
  for (int i = 0; i < 12; ++i) {
    char stem[16];
    std::snprintf(stem, sizeof stem, "%06d", i);
    ASSERT_TRUE(fs::exists(dir / "gt" / (std::string(stem) + ".pcd"))) << stem;
    const Npy surface = ReadNpy(dir / "gt" / (std::string(stem) + "_surface.npy"));
    EXPECT_NE(surface.header.find("'descr': '<f4'"), std::string::npos) << surface.header;
    EXPECT_NE(surface.header.find("'shape': (480, 640, 2)"), std::string::npos) << surface.header;
    EXPECT_EQ(surface.data_bytes, 480u * 640 * 2 * 4);
    const Npy labels = ReadNpy(dir / "gt" / (std::string(stem) + "_labels.npy"));
    EXPECT_NE(labels.header.find("'shape': (480, 640, 3)"), std::string::npos) << labels.header;
    EXPECT_EQ(labels.data_bytes, 480u * 640 * 3);
  }
  EXPECT_FALSE(fs::exists(dir / "gt" / "000012.pcd"));
  EXPECT_EQ(::articula::testing::CountLines(Slurp(dir / "gt" / "frames.csv")), 13);
  EXPECT_EQ(::articula::testing::CountLines(Slurp(dir / "gt" / "markers.csv")), 1 + 12 * 47);
  EXPECT_NE(Slurp(dir / "gt" / "phones.csv").find("\ng,"), std::string::npos);  // "glue"
  EXPECT_NE(Slurp(dir / "gt" / "truth.json").find("\"frames\": 12"), std::string::npos);

  const auto rec = RunCli("reconstruct " + (dir / "s.mcap").string() + " -o " + (dir / "rec").string() +
                              " --every 11 --format pcd",
                          dir);
  ASSERT_EQ(rec.code, 0) << rec.err;
  // 3D frame 11 against its truth, over valid pixels lit and away from
  // edges: the ps3+2 noise bound on the face is 0.38 mm
  // (tests/sim/rig_simulator_test.cc); 1.25x for motion within the group.
  auto got = io::ReadPcd((dir / "rec" / "000011.pcd").string());
  auto want = io::ReadPcd((dir / "gt" / "000011.pcd").string());
  ASSERT_TRUE(got) << got.message();
  ASSERT_TRUE(want) << want.message();
  const std::string label_bytes = Slurp(dir / "gt" / "000011_labels.npy");
  const uint8_t* labels = reinterpret_cast<const uint8_t*>(label_bytes.data()) + (label_bytes.size() - 480 * 640 * 3);
  double sum2 = 0;
  int n = 0;
  for (int y = 0; y < 480; ++y)
    for (int x = 0; x < 640; ++x) {
      const uint8_t* l = labels + 3 * (y * 640 + x);
      const cv::Vec3f p = got->points_mm(y, x);
      if (std::isnan(p[2]) || !l[1] || l[2]) continue;
      const double e = cv::norm(cv::Vec3d(p) - cv::Vec3d(want->points_mm(y, x)));
      if (e > 5) continue;
      sum2 += e * e;
      ++n;
    }
  ASSERT_GT(n, 150000);
  EXPECT_LT(std::sqrt(sum2 / n), 1.25 * 0.38);
}

// --truth-every thins the per-pixel files only: the tables keep every 3D
// frame (the trainer's tests read the articulation of every frame).
TEST(SimulateCli, TruthEveryThinsTheArraysButTheTablesKeepEveryFrame) {
  const fs::path dir = Scratch("truth_every");
  const auto r = RunCli(std::string("simulate ") + kText + " --seconds 0.3 --ground-truth " + (dir / "gt").string() +
                            " --truth-every 5 -o " + (dir / "s.mcap").string(),
                        dir);
  ASSERT_EQ(r.code, 0) << r.err;
  for (int i = 0; i < 12; ++i) {
    char stem[16];
    std::snprintf(stem, sizeof stem, "%06d", i);
    EXPECT_EQ(fs::exists(dir / "gt" / (std::string(stem) + ".pcd")), i % 5 == 0) << stem;
  }
  const std::string frames = Slurp(dir / "gt" / "frames.csv");
  EXPECT_EQ(::articula::testing::CountLines(frames), 13);
  EXPECT_NE(frames.find("\n11,"), std::string::npos);
  EXPECT_EQ(::articula::testing::CountLines(Slurp(dir / "gt" / "markers.csv")), 1 + 12 * 47);
  const std::string json = Slurp(dir / "gt" / "truth.json");
  EXPECT_NE(json.find("\"frames\": 12"), std::string::npos) << json;
  EXPECT_NE(json.find("\"array_frames\": 3"), std::string::npos) << json;
}

TEST(SimulateCli, ExportsAnotherPersonsNeutralFaceInMetresYUp) {
  const fs::path dir = Scratch("neutral");
  const auto r = RunCli("simulate --export-neutral " + (dir / "b.ply").string() +
                            " --identity face_width=1.1,face_length=0.92,nose=1.25,lip_thickness=1.3,jaw_width=1.15",
                        dir);
  ASSERT_EQ(r.code, 0) << r.err;
  auto mesh = io::ReadPly((dir / "b.ply").string());
  ASSERT_TRUE(mesh) << mesh.message();
  auto material = io::ReadNpy((dir / "b.material.npy").string());
  ASSERT_TRUE(material) << material.message();
  ASSERT_EQ(material->rows, static_cast<int>(mesh->vertices_mm.size()));
  ASSERT_EQ(material->cols, 2);
  // Metres, y up: the face is 2 x 77 mm wide and 2 x 92 mm long at most
  // (the rim is cut), the forehead (material y < 0) above the chin.
  float min_x = 1e9f, max_x = -1e9f, min_y = 1e9f, max_y = -1e9f;
  for (size_t i = 0; i < mesh->vertices_mm.size(); ++i) {
    const Eigen::Vector3f& v = mesh->vertices_mm[i];
    min_x = std::min(min_x, v.x());
    max_x = std::max(max_x, v.x());
    min_y = std::min(min_y, v.y());
    max_y = std::max(max_y, v.y());
    EXPECT_EQ(v.y() > 0, material->at<double>(static_cast<int>(i), 1) < 0) << i;
  }
  EXPECT_GT(max_x - min_x, 0.12f);
  EXPECT_LT(max_x - min_x, 0.154f);
  EXPECT_GT(max_y - min_y, 0.15f);
  EXPECT_LT(max_y - min_y, 0.184f);
  // A bad identity: one error, nothing written.
  const auto bad = RunCli("simulate --export-neutral " + (dir / "c.ply").string() + " --identity ears=2", dir);
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("unknown field 'ears'"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir / "c.ply"));
  EXPECT_FALSE(fs::exists(dir / "c.material.npy"));
  const auto identity_alone = RunCli(std::string("simulate ") + kText + " --identity nose=1.2 -o " + (dir / "s.mcap").string(), dir);
  EXPECT_EQ(identity_alone.code, 2);
  EXPECT_NE(identity_alone.err.find("--identity is for --export-neutral"), std::string::npos) << identity_alone.err;
}

TEST(SimulateCli, BadInputGivesOneErrorAndNoOutput) {
  const fs::path dir = Scratch("bad");
  const std::string out = (dir / "s.mcap").string();
  struct Case {
    std::string args, message;
  };
  fs::create_directories(dir / "full");
  std::ofstream(dir / "full" / "x") << "x";
  std::ofstream(dir / "empty.txt") << "# only a comment\n\n";
  const Case cases[] = {
      {std::string(kText) + " --codec zebra -o " + out, "zebra"},
      {std::string(kText) + " --seconds 0.001 -o " + out, "shorter than one pattern group"},
      {std::string(kText) + " --seconds -2 -o " + out, "--seconds"},
      {std::string(kText) + " --noise -1 -o " + out, "--noise"},
      {std::string(kText) + " --ground-truth " + (dir / "t").string() + " --truth-every 0 -o " + out, "--truth-every"},
      {std::string(kText), "missing -o"},
      {std::string(kText) + " --ground-truth " + (dir / "full").string() + " -o " + out, "not empty"},
      {"--sentences " + (dir / "missing.txt").string() + " -o " + out, "missing.txt: cannot open"},
      {"--sentences " + (dir / "empty.txt").string() + " -o " + out, "no sentences"},
  };
  for (const Case& c : cases) {
    const auto r = RunCli("simulate " + c.args, dir);
    EXPECT_EQ(r.code, 2) << c.args;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << ": " << r.err;
    EXPECT_FALSE(fs::exists(out)) << c.args;
  }
  // Nothing left beside the outputs either (no scratch files).
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir)) entries += e.path().filename() != "full" && e.path().filename() != "empty.txt";
  EXPECT_EQ(entries, 0);
}

}  // namespace
}  // namespace articula
