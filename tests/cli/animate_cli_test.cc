// `articula animate` end to end: a space trained on a short virtual-rig
// session, a sentence it never heard spoken by Festival (and the same at
// 48 kHz), animated into a .glb the Khronos validator accepts, a .wav
// beside it, a PLY per frame, a picture strip and an MP4 with the audio;
// people's recordings whose bilabials close; and the bad inputs it
// must refuse, each one error, exit 2, nothing written.
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "pipeline/io/wav_io.h"
#include "pipeline/model/viseme_space_file.h"
#include "pipeline/speech/aligner.h"
#include "pipeline/synth/animation.h"
#include "pipeline/speech/festival.h"
#include "pipeline/speech/resample.h"
#include "tests/support/cli_runner.h"
#include "tests/support/test_data.h"

namespace articula {
namespace {

namespace fs = std::filesystem;
using ::articula::testing::RunCapture;
using ::articula::testing::RunCli;

constexpr const char* kTrainText =
    "The birch canoe slid on the smooth planks. Glue the sheet to the dark blue background.";
constexpr const char* kNewText = "A rod is used to catch pink salmon.";

class AnimateCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::TempDir("animate_cli_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    const auto sim = RunCli(std::string("simulate --text \"") + kTrainText + "\" --seed 2 -o " + (dir_ / "s.mcap").string(), dir_);
    ASSERT_EQ(sim.code, 0) << sim.err;
    const auto train = RunCli("train " + (dir_ / "s.mcap").string() + " --components 10 --pca-every 4 --quiet -o " +
                                  (dir_ / "space.mcap").string(),
                              dir_);
    ASSERT_EQ(train.code, 0) << train.err;
    auto u = speech::Synthesize(kNewText);
    ASSERT_TRUE(u) << u.message();
    audio_s_ = u->audio.duration_s();
    ASSERT_TRUE(io::WriteWav(u->audio, (dir_ / "new.wav").string()));
  }
  fs::path dir_;
  double audio_s_ = 0;
};

TEST_F(AnimateCli, WritesAGltfAWavPlyFramesAndAPicture) {
  const auto r = RunCli("animate --space " + (dir_ / "space.mcap").string() + " " + (dir_ / "new.wav").string() +
                            " --text \"" + kNewText + "\" -o " + (dir_ / "out.glb").string() + " -o " +
                            (dir_ / "frames/").string() + " --picture " + (dir_ / "strip.png").string() + " --video " +
                            (dir_ / "face.mp4").string(),
                        dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("dominance path"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::is_regular_file(dir_ / "out.glb"));
  EXPECT_TRUE(fs::is_regular_file(dir_ / "out.wav"));
  auto wav = io::ReadAudio((dir_ / "out.wav").string());
  ASSERT_TRUE(wav) << wav.message();
  EXPECT_NEAR(wav->duration_s(), audio_s_, 1e-3);
  // 25 fps over the audio: one PLY per frame.
  int plys = 0;
  for (const auto& e : fs::directory_iterator(dir_ / "frames")) plys += e.path().extension() == ".ply" ? 1 : 0;
  EXPECT_EQ(plys, static_cast<int>(std::ceil(audio_s_ * 25 - 1e-9))) << audio_s_;
  EXPECT_FALSE(cv::imread((dir_ / "strip.png").string()).empty());
  // The video: H.264 frames at 25 fps for the audio's length, and the audio.
  const std::string probe = RunCapture("ffprobe -v error -count_frames -show_entries stream=codec_name,nb_read_frames "
                                       "-of csv=p=0 '" + (dir_ / "face.mp4").string() + "' 2>&1");
  EXPECT_NE(probe.find("h264," + std::to_string(static_cast<int>(std::ceil(audio_s_ * 25 - 1e-9)))), std::string::npos)
      << probe;
  EXPECT_NE(probe.find("aac,"), std::string::npos) << probe;
  EXPECT_FALSE(fs::exists(dir_ / "face.wav"));

  const fs::path interop = ARTICULA_INTEROP_DIR;
  if (!fs::is_regular_file(interop / "node_modules" / "gltf-validator" / "package.json") ||
      RunCapture("command -v node").empty())
    GTEST_SKIP() << "gltf-validator not installed: run 'make test' or 'npm ci --prefix " << interop.string() << "'";
  const std::string report =
      RunCapture("node " + (interop / "validate_gltf.mjs").string() + " '" + (dir_ / "out.glb").string() + "' 2>&1");
  EXPECT_NE(report.find("\"numErrors\":0"), std::string::npos) << report;
  EXPECT_NE(report.find("\"numWarnings\":0"), std::string::npos) << report;
  EXPECT_NE(report.find("\"animationCount\":1"), std::string::npos) << report;
}

TEST_F(AnimateCli, AudioAtAnotherRateIsResampledAndThePapersMethodRuns) {
  auto a = io::ReadAudio((dir_ / "new.wav").string());
  ASSERT_TRUE(a) << a.message();
  auto up = speech::ToMono(*a, 48000);
  ASSERT_TRUE(up) << up.message();
  io::Audio high;
  high.sample_rate_hz = 48000;
  high.channels = 1;
  high.samples = *up;
  ASSERT_TRUE(io::WriteWav(high, (dir_ / "new48k.wav").string()));
  const auto r = RunCli("animate --space " + (dir_ / "space.mcap").string() + " " + (dir_ / "new48k.wav").string() +
                            " --text \"" + kNewText + "\" --method paper --fps 50 -o " + (dir_ / "paper.glb").string(),
                        dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("paper path"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find(std::to_string(static_cast<int>(std::ceil(audio_s_ * 50 - 1e-9))) + " frames at 50 fps"),
            std::string::npos)
      << r.out;
}

// A person's recording (alsa-utils' Front_Center.wav, 44.1 kHz): animates
// without error, as many frames as its audio.
TEST_F(AnimateCli, AHumanRecordingAnimates) {
  const fs::path wav = "/usr/share/sounds/alsa/Front_Center.wav";
  if (!fs::exists(wav)) GTEST_SKIP() << wav << " not found (Debian's alsa-utils installs it)";
  auto a = io::ReadAudio(wav.string());
  ASSERT_TRUE(a) << a.message();
  const auto r = RunCli("animate --space " + (dir_ / "space.mcap").string() + " " + wav.string() +
                            " --text \"Front center\" -o " + (dir_ / "human.glb").string() + " --picture " +
                            (dir_ / "human.png").string(),
                        dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find(std::to_string(static_cast<int>(std::ceil(a->duration_s() * 25 - 1e-9))) + " frames at 25 fps"),
            std::string::npos)
      << r.out;
  EXPECT_TRUE(fs::is_regular_file(dir_ / "human.glb"));
}

// People saying words with bilabials (ktuberling-data's recordings, Ogg
// Vorbis at 44.1 kHz): each animates, and on every aligned /p b m/ the
// synthesized lips close (gap <= 1 mm, as the evaluation counts closure).
TEST_F(AnimateCli, APersonsBilabialsClose) {
  const fs::path sounds = "/usr/share/ktuberling/sounds/en";
  if (!fs::is_directory(sounds)) GTEST_SKIP() << sounds << " not found (Debian's ktuberling-data installs it)";
  auto space = model::ReadVisemeSpace((dir_ / "space.mcap").string());
  ASSERT_TRUE(space) << space.message();
  auto models = synth::PrepareMethod(*space, synth::Method::kDominance);
  ASSERT_TRUE(models) << models.message();
  auto aligner = speech::Aligner::Create();
  ASSERT_TRUE(aligner) << aligner.message();
  int bilabials = 0;
  for (const auto& [file, text] : std::vector<std::pair<std::string, std::string>>{
           {"pizzeria_pepperoni.ogg", "pepperoni"}, {"umbrella.ogg", "umbrella"}, {"pizzeria_mushroom.ogg", "mushroom"}}) {
    const fs::path ogg = sounds / file;
    const std::string png = (dir_ / (text + ".png")).string();
    const auto r = RunCli("animate --space " + (dir_ / "space.mcap").string() + " " + ogg.string() + " --text " + text +
                              " -o " + (dir_ / (text + ".glb")).string() + " --picture " + png,
                          dir_);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("lips closed on 2 of 2 /p b m/"), std::string::npos) << r.out;
    EXPECT_FALSE(cv::imread(png).empty()) << png;
    auto audio = io::ReadAudio(ogg.string());
    ASSERT_TRUE(audio) << audio.message();
    auto mono = speech::ToMono(*audio);
    ASSERT_TRUE(mono) << mono.message();
    auto alignment = (*aligner)->Align(*mono, text);
    ASSERT_TRUE(alignment) << text << ": " << alignment.message();
    auto path = synth::AnimatePath(*space, *alignment, synth::Method::kDominance, 25, *models);
    ASSERT_TRUE(path) << path.message();
    const std::vector<double> gaps = synth::PathLipGaps(*space, *path);
    ASSERT_EQ(gaps.size(), static_cast<size_t>(path->cols()));
    for (const speech::AlignedPhone& p : alignment->phones) {
      if (p.phone != "P" && p.phone != "B" && p.phone != "M") continue;
      ++bilabials;
      EXPECT_LE(synth::LeastWithin(gaps, 25, p.start_s, p.end_s), 1.0) << text << ": /" << p.phone << "/ at " << p.start_s << " s";
    }
  }
  EXPECT_EQ(bilabials, 6);  // pepperoni's two /p/, umbrella's /m b/, mushroom's two /m/
}

TEST_F(AnimateCli, BadInputIsOneErrorAndNothingIsWritten) {
  const std::string space = (dir_ / "space.mcap").string(), audio = (dir_ / "new.wav").string();
  const std::string outputs = " -o " + (dir_ / "x.glb").string() + " -o " + (dir_ / "xdir/").string() + " --picture " +
                              (dir_ / "x.png").string() + " --video " + (dir_ / "x.mp4").string();
  const auto expect_error = [&](const std::string& args, const std::string& needle) {
    const auto r = RunCli("animate " + args, dir_);
    EXPECT_EQ(r.code, 2) << args << "\n" << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << args << "\n" << r.err;
    for (const char* name : {"x.glb", "x.wav", "xdir", "x.png", "x.mp4", ".xdir.partial"})
      EXPECT_FALSE(fs::exists(dir_ / name)) << args;
  };
  expect_error("--space " + (dir_ / "s.mcap").string() + " " + audio + " --text \"" + kNewText + "\"" + outputs,
               "not a viseme space");
  expect_error("--space " + space + " " + audio + " --text \"Glue the sheet to the dark blue background.\"" + outputs,
               "new.wav");
  expect_error("--space " + space + " " + audio + " --text \"" + kNewText + "\" -o " + (dir_ / "x.txt").string(),
               "expected a .glb file");
  expect_error("--space " + space + " " + audio + " --text \"" + kNewText + "\" --method best" + outputs,
               "--method best: expected paper, trajectory or dominance");
  expect_error("--space " + space + " " + (dir_ / "nosuch.wav").string() + " --text \"" + kNewText + "\"" + outputs,
               "nosuch.wav");
  expect_error("--space " + space + " " + audio + outputs, "no text");
}

}  // namespace
}  // namespace articula
