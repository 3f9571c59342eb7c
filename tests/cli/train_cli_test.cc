// `articula train` end to end on a short virtual-rig session: the whole
// chain from the session (registration, alignment, analysis) with pictures,
// a .glb the Khronos validator accepts and `articula inspect` summarising
// the space; registered files reused, a session without transcript counted
// and left out; and the bad inputs it must refuse (a session of another
// rig: exit 2, one error, nothing written).
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "pipeline/io/session.h"
#include "pipeline/model/viseme_space_file.h"
#include "tests/support/cli_runner.h"
#include "tests/support/test_data.h"

namespace articula {
namespace {

namespace fs = std::filesystem;
using ::articula::testing::RunCapture;
using ::articula::testing::RunCli;

constexpr const char* kText = "The birch canoe slid on the smooth planks. Glue the sheet to the dark blue background.";

fs::path Simulate(const fs::path& dir) {
  const fs::path s = dir / "s.mcap";
  const auto r = RunCli(std::string("simulate --text \"") + kText + "\" --seed 2 -o " + s.string(), dir);
  EXPECT_EQ(r.code, 0) << r.err;
  return s;
}

// A copy of a session without its transcript, or on another rig (the
// camera's focal length changed).
struct Copier final : io::SessionVisitor {
  io::SessionWriter* w = nullptr;
  bool transcript = true;
  void OnFrame(const CameraFrame& f) override { EXPECT_TRUE(w->WriteFrame(f)); }
  void OnTrigger(const TriggerEvent& t) override { EXPECT_TRUE(w->WriteTrigger(t)); }
  void OnAudio(const io::AudioBlock& a) override { EXPECT_TRUE(w->WriteAudio(a)); }
  void OnTranscript(const io::TranscriptEntry& e) override {
    if (transcript) {
      EXPECT_TRUE(w->WriteTranscript(e));
    }
  }
};

void Copy(const fs::path& from, const fs::path& to, bool transcript, double focal_delta) {
  auto info = io::ReadSession(from.string(), nullptr);
  ASSERT_TRUE(info) << info.message();
  io::RigDescription rig = info->rig;
  rig.calibration.camera_matrix(0, 0) += focal_delta;
  auto w = io::SessionWriter::Create(to.string(), rig);
  ASSERT_TRUE(w) << w.message();
  Copier c;
  c.w = w->get();
  c.transcript = transcript;
  ASSERT_TRUE(io::ReadSession(from.string(), &c));
  ASSERT_TRUE((*w)->Close());
}

TEST(TrainCli, TrainsFromASessionWithPicturesAGltfAndASummary) {
  const fs::path dir = testing::TempDir("train_cli_chain");
  const fs::path session = Simulate(dir);
  const auto r = RunCli("train " + session.string() + " -o " + (dir / "space.mcap").string() +
                            " --components 20 --pca-every 4 --pictures " + (dir / "pics").string() + " --gltf " +
                            (dir / "space.glb").string() + " --gltf-components 5",
                        dir);
  ASSERT_EQ(r.code, 0) << r.err;
  // Progress per stage on stderr, the summary on stdout.
  for (const char* stage : {"aligning", "registering", "sample", "pca", "project", "cluster"})
    EXPECT_NE(r.err.find(stage), std::string::npos) << stage << "\n" << r.err;
  EXPECT_NE(r.out.find("left out: 0 without transcript, 0 not registered"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("time: align"), std::string::npos) << r.out;
  // No scratch file left beside the output.
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().string().find("registering"), std::string::npos) << e.path();

  auto space = model::ReadVisemeSpace((dir / "space.mcap").string());
  ASSERT_TRUE(space) << space.message();
  EXPECT_EQ(space->components(), 20);
  EXPECT_EQ(space->weights_source, "mouth");
  EXPECT_EQ(space->sessions, std::vector<std::string>{session.string()});
  EXPECT_EQ(space->provenance.at("options.pca_every"), "4");
  // Every frame used is in a cluster; one in four went into the PCA.
  int clustered = 0, sampled = 0;
  for (const auto& c : space->clusters) clustered += c.frames;
  for (const auto& f : space->frames) sampled += f.pca_sample ? 1 : 0;
  EXPECT_EQ(clustered, static_cast<int>(space->frames.size()));
  EXPECT_EQ(sampled, space->shape.samples);
  EXPECT_NEAR(sampled, space->frames.size() / 4.0, 1.0);
  // ~6 s of speech at 40 Hz: most frames are inside it.
  EXPECT_GT(space->frames.size(), 150u);
  EXPECT_EQ(std::stoul(space->provenance.at("frames.used")) + std::stoul(space->provenance.at("rejected.outside_speech")) +
                std::stoul(space->provenance.at("rejected.incomplete")),
            std::stoul(space->provenance.at("frames.total")));

  for (const char* name : {"reference.png", "components.png", "phones.png", "variance.png", "weights.png", "scatter.png"}) {
    const cv::Mat image = cv::imread((dir / "pics" / name).string());
    EXPECT_FALSE(image.empty()) << name;
  }

  const auto inspect = RunCli("inspect " + (dir / "space.mcap").string(), dir);
  ASSERT_EQ(inspect.code, 0) << inspect.err;
  EXPECT_NE(inspect.out.find("viseme space"), std::string::npos) << inspect.out;
  EXPECT_NE(inspect.out.find("20 components, weights mouth"), std::string::npos) << inspect.out;
  EXPECT_NE(inspect.out.find("phone clusters"), std::string::npos) << inspect.out;
  const auto json = RunCli("inspect --json " + (dir / "space.mcap").string(), dir);
  ASSERT_EQ(json.code, 0) << json.err;
  EXPECT_NE(json.out.find("\"kind\":\"viseme_space\""), std::string::npos) << json.out;
  EXPECT_NE(json.out.find("\"components\":20"), std::string::npos) << json.out;

  const fs::path interop = ARTICULA_INTEROP_DIR;
  if (!fs::is_regular_file(interop / "node_modules" / "gltf-validator" / "package.json") ||
      !fs::is_regular_file(interop / "node_modules" / "@mcap" / "core" / "package.json") ||
      RunCapture("command -v node").empty())
    GTEST_SKIP() << "gltf-validator or @mcap/core not installed: run 'make test' or 'npm ci --prefix " << interop.string() << "'";
  // The official MCAP reader opens the space and decodes its messages
  // with the protobuf schemas inside (what a Python or TypeScript user has).
  const std::string mcap = RunCapture("node " + (interop / "read_mcap.mjs").string() + " " + (dir / "space.mcap").string() + " 2>&1");
  EXPECT_NE(mcap.find("\"/viseme_space/shape\":1"), std::string::npos) << mcap.substr(0, 2000);
  EXPECT_NE(mcap.find("\"/viseme_space/cluster\":" + std::to_string(space->clusters.size())), std::string::npos)
      << mcap.substr(0, 2000);
  EXPECT_NE(mcap.find("\"/viseme_space/frame\":" + std::to_string(space->frames.size())), std::string::npos)
      << mcap.substr(0, 2000);
  EXPECT_NE(mcap.find("\"phone\":\"" + space->clusters[0].phone + "\""), std::string::npos) << mcap.substr(0, 2000);
  EXPECT_NE(mcap.find("\"streamDone\":true"), std::string::npos) << mcap.substr(0, 2000);
  EXPECT_EQ(mcap.find("error"), std::string::npos) << mcap.substr(0, 2000);
  const std::string report =
      RunCapture("node " + (interop / "validate_gltf.mjs").string() + " '" + (dir / "space.glb").string() + "' 2>&1");
  EXPECT_NE(report.find("\"numErrors\":0"), std::string::npos) << report;
  EXPECT_NE(report.find("\"numWarnings\":0"), std::string::npos) << report;
}

TEST(TrainCli, ReusesRegisteredFilesAndLeavesOutASessionWithoutTranscript) {
  const fs::path dir = testing::TempDir("train_cli_registered");
  const fs::path session = Simulate(dir);
  Copy(session, dir / "silent.mcap", false, 0);
  // The registered file holds both sessions; the one without transcript is still left out, once.
  const auto reg = RunCli("register " + session.string() + " " + (dir / "silent.mcap").string() + " -o " +
                              (dir / "reg.mcap").string() + " --quiet",
                          dir);
  ASSERT_EQ(reg.code, 0) << reg.err;
  const auto other_reference = RunCli("train " + session.string() + " --registered " + (dir / "reg.mcap").string() +
                                          " --reference " + session.string() + ":3 -o " + (dir / "x.mcap").string(),
                                      dir);
  EXPECT_EQ(other_reference.code, 2);
  EXPECT_NE(other_reference.err.find("was registered to " + session.string() + " 3D frame 0"), std::string::npos)
      << other_reference.err;
  EXPECT_FALSE(fs::exists(dir / "x.mcap"));
  const auto r = RunCli("train " + session.string() + " " + (dir / "silent.mcap").string() + " --registered " +
                            (dir / "reg.mcap").string() + " --components 10 -o " + (dir / "space.mcap").string(),
                        dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err.find("registering"), std::string::npos) << "registered again:\n" << r.err;
  EXPECT_NE(r.out.find("silent.mcap"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("(no transcript: left out)"), std::string::npos) << r.out;
  auto space = model::ReadVisemeSpace((dir / "space.mcap").string());
  ASSERT_TRUE(space) << space.message();
  const uint64_t total = std::stoul(space->provenance.at("frames.total"));
  const uint64_t silent = std::stoul(space->provenance.at("rejected.no_transcript"));
  EXPECT_EQ(silent * 2, total);  // the copy has as many frames as the session
  for (const auto& f : space->frames) EXPECT_EQ(f.session, 0u);
  EXPECT_EQ(std::stoul(space->provenance.at("frames.used")) + std::stoul(space->provenance.at("rejected.outside_speech")) +
                std::stoul(space->provenance.at("rejected.incomplete")) + silent,
            total);
}

TEST(TrainCli, BadInputIsOneClearErrorAndNothingIsWritten) {
  const fs::path dir = testing::TempDir("train_cli_bad");
  const fs::path session = Simulate(dir);
  Copy(session, dir / "other.mcap", true, 25.0);
  const std::string out = (dir / "space.mcap").string();
  const auto expect_error = [&](const std::string& args, const std::string& needle) {
    const auto r = RunCli("train " + args, dir);
    EXPECT_EQ(r.code, 2) << args << "\n" << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << args << "\n" << r.err;
    EXPECT_EQ(r.err.find("error: ", r.err.find("error: ") + 1), std::string::npos) << "more than one error:\n" << r.err;
    EXPECT_FALSE(fs::exists(out)) << args;
    EXPECT_FALSE(fs::exists(dir / "space.glb")) << args;
    EXPECT_FALSE(fs::exists(dir / "pics")) << args;
    for (const auto& e : fs::directory_iterator(dir))
      EXPECT_EQ(e.path().string().find("registering"), std::string::npos) << e.path();
  };
  const std::string outputs = " -o " + out + " --gltf " + (dir / "space.glb").string() + " --pictures " + (dir / "pics").string();
  expect_error(session.string() + " " + (dir / "other.mcap").string() + outputs, "other.mcap: recorded on another rig");
  expect_error(session.string() + " -o " + (dir / "space.txt").string(), "expected a .mcap file");
  expect_error(session.string() + outputs + " --components 0", "--components must be >= 1");
  expect_error(session.string() + outputs + " --weights nosuch.txt", "--weights nosuch.txt");
  expect_error(session.string() + outputs + " --registered " + session.string(), "not a registered sequence");
  expect_error((dir / "nosuch.mcap").string() + outputs, "nosuch.mcap");
}

}  // namespace
}  // namespace articula
