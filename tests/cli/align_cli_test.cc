// `articula align` as a user runs it: real PocketSphinx, espeak-ng,
// Festival, files and sessions. The accuracy targets of the aligner are
// asserted here on Festival's exact phone timings; every bad input gets
// exit code 2, one clear line and no output file.
#include <cmath>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "clients/cli/align_evaluation.h"
#include "clients/cli/speech_script.h"
#include "pipeline/speech/arpabet.h"
#include "tests/support/cli_runner.h"
#include "tests/support/test_data.h"

namespace articula {
namespace {

namespace fs = std::filesystem;
using ::articula::testing::RunCli;
using ::articula::testing::Slurp;

constexpr const char* kFrontCenter = "/usr/share/sounds/alsa/Front_Center.wav";

fs::path Scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("articula_align_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

bool HaveTools() { return fs::exists(kFrontCenter) && fs::exists("/usr/share/pocketsphinx/model/en-us/en-us/mdef"); }
#define REQUIRE_TOOLS()                                                                                      \
  if (!HaveTools())                                                                                          \
  GTEST_SKIP() << "alsa-utils or pocketsphinx-en-us missing (deploy/install-deps.sh installs them)"

fs::path Harvard() { return ::articula::testing::SharedDir() / "data" / "speech" / "harvard.txt"; }

// The targets, on the first two Harvard lists spoken by Festival's
// kal_diphone voice: median boundary error <= 15 ms, >= 90 % of boundaries
// within 30 ms (a boundary the aligner does not have counts as outside).
// 10 ms frames quantise a boundary by up to 5 ms; the rest is the model.
TEST(AlignFestival, HarvardSentencesMeetTheTargets) {
  REQUIRE_TOOLS();
  if (!fs::exists(Harvard())) GTEST_SKIP() << Harvard() << " missing (../shared/data/speech)";
  if (std::system("command -v festival >/dev/null 2>&1") != 0) GTEST_SKIP() << "festival not installed";
  auto sentences = cli::ReadSentences(Harvard().string());
  ASSERT_TRUE(sentences) << sentences.message();
  ASSERT_EQ(sentences->size(), 20u);
  auto ev = cli::EvaluateWithFestival(*sentences, speech::AlignerOptions(), "", nullptr);
  ASSERT_TRUE(ev) << ev.message();
  EXPECT_EQ(ev->failed, 0);
  const auto& t = ev->total;
  std::printf("Festival, %zu sentences: %d boundaries, %d found, median %.1f ms, within 30 ms %.1f%%, %.3fx real time\n",
              ev->sentences.size(), t.boundaries, t.found, t.median_abs_ms, 100 * t.within_30ms, ev->align_s / ev->audio_s);
  EXPECT_GT(t.boundaries, 500);  // 20 sentences of 25-33 phones
  EXPECT_LE(t.median_abs_ms, 15.0);
  EXPECT_GE(t.within_30ms, 0.90);
  EXPECT_LT(std::abs(t.mean_ms), 5.0);  // no offset between the clocks: half a frame at most
  EXPECT_TRUE(ev->MeetsTargets());
}

TEST(AlignCli, EvaluatePrintsTheFigures) {
  REQUIRE_TOOLS();
  if (std::system("command -v festival >/dev/null 2>&1") != 0) GTEST_SKIP() << "festival not installed";
  const fs::path dir = Scratch("evaluate");
  std::ofstream(dir / "two.txt") << "# two sentences\nThe birch canoe slid on the smooth planks.\nRice is often served in round bowls.\n";
  auto r = RunCli("align --evaluate " + (dir / "two.txt").string() + " --keep " + (dir / "keep").string() + " --json", dir);
  EXPECT_EQ(r.code, 0) << r.err << r.out;
  EXPECT_NE(r.out.find("\"sentences\": 2, \"failed\": 0"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"targets_met\": true"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(dir / "keep" / "01.wav"));
  const std::string tg = Slurp(dir / "keep" / "02.TextGrid");
  EXPECT_NE(tg.find("name = \"reference\""), std::string::npos);
  EXPECT_NE(tg.find("text = \"bowls\""), std::string::npos);
}

TEST(AlignCli, HumanSpeechToEveryFormat) {
  REQUIRE_TOOLS();
  const fs::path dir = Scratch("formats");
  auto r = RunCli(std::string("align ") + kFrontCenter + " --text 'Front, center.' -o " + (dir / "a.TextGrid").string() +
                      " -o " + (dir / "a.json").string() + " -o " + (dir / "a.tsv").string() + " --visemes lipsync15 --picture " +
                      (dir / "a.png").string(),
                  dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("2 words (0 pronounced by espeak-ng, 0 unmatched), 10 phones"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("[align]"), std::string::npos);  // progress
  const std::string check = "python3 -c \"import json; d=json.load(open('" + (dir / "a.json").string() +
                            "')); w=d['words']; assert [x['text'] for x in w]==['Front','center'], w; "
                            "assert w[0]['end_s'] <= w[1]['start_s'] and d['complete'] and d['visemes']=='lipsync15'; "
                            "assert len(d['viseme_classes'])==15\"";
  EXPECT_EQ(std::system(check.c_str()), 0);
  const std::string tsv = Slurp(dir / "a.tsv");
  EXPECT_EQ(tsv.rfind("tier\tstart_s\tend_s\tlabel\nword\t", 0), 0u) << tsv;
  const std::string tg = Slurp(dir / "a.TextGrid");
  EXPECT_NE(tg.find("name = \"visemes\""), std::string::npos);
  EXPECT_NE(tg.find("text = \"center\""), std::string::npos);
  // The picture: 3 px per 10 ms frame after a 70 px label column (1.428 s:
  // 143 frames); waveform 60, spectrogram 200, axis 18, three tiers of 28.
  const cv::Mat3b png = cv::imread((dir / "a.png").string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(png.empty());
  EXPECT_EQ(png.cols, 70 + 3 * 143);
  EXPECT_EQ(png.rows, 60 + 200 + 18 + 3 * 28 + 4);
  // A word boundary is a red line down the spectrogram, at its time.
  const std::string json = Slurp(dir / "a.json");
  const size_t at = json.find("\"text\": \"center\", \"start_s\": ");
  ASSERT_NE(at, std::string::npos);
  const double start = std::stod(json.substr(at + 29));
  const cv::Vec3b line = png(160, 70 + static_cast<int>(std::lround(start * 300)));
  EXPECT_GT(line[2], 150);  // red (BGR)
  EXPECT_LT(line[0], 80);
}

TEST(AlignCli, PhoneticModeSaysItIsLessReliable) {
  REQUIRE_TOOLS();
  const fs::path dir = Scratch("phonetic");
  auto r = RunCli(std::string("align ") + kFrontCenter + " --phonetic -o " + (dir / "p.json").string(), dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("less reliable"), std::string::npos) << r.err;
  EXPECT_NE(Slurp(dir / "p.json").find("\"from_text\": false"), std::string::npos);
}

TEST(AlignCli, BadInputIsExitCodeTwoAndNoOutput) {
  REQUIRE_TOOLS();
  const fs::path dir = Scratch("bad");
  const std::string out = (dir / "out.json").string();
  std::ofstream(dir / "empty.txt") << "  \n";
  std::ofstream(dir / "noise.wav") << "RIFF but not really";
  std::ofstream(dir / "odd.txt") << "front \xe2\x98\x83 center";
  const std::string audio = kFrontCenter;
  const std::pair<std::string, std::string> cases[] = {
      {"align " + (dir / "missing.wav").string() + " --text 'front center' -o " + out, "missing.wav"},
      {"align " + (dir / "noise.wav").string() + " --text 'front center' -o " + out, "not a readable audio file"},
      {"align " + audio + " --text '   ' -o " + out, "empty text"},
      {"align " + audio + " --text-file " + (dir / "empty.txt").string() + " -o " + out, "empty text"},
      {"align " + audio + " --text-file " + (dir / "none.txt").string() + " -o " + out, "cannot open text file"},
      {"align " + audio + " --text 'front center and a long sentence that takes more time to say than this file has' -o " + out,
       "shorter than its text can be spoken in"},
      {"align " + audio + " --text 'front \xe2\x98\x83 center' -o " + out, "unknown character U+2603"},
      {"align " + audio + " --text 'side right' -o " + out, "does not match the audio"},
      {"align " + audio + " --text 'front' -o " + out, "is in no word of the text"},
      {"align " + audio + " --text 'front center' -o " + (dir / "out.csv").string(), "unknown output format"},
      {"align " + audio + " --text 'front center'", "missing -o"},
      {"align " + audio + " -o " + out, "no text"},
      {"align " + audio + " --text a --text-file b -o " + out, "not both"},
      {"align " + audio + " --text 'front center' --visemes nosuch -o " + out, "cannot open viseme table"},
      {"align " + audio + " --text 'front center' --picture " + (dir / "p.jpg").string() + " -o " + out,
       "--picture expects a .png path"},
      // The text's errors name where the text came from.
      {"align " + audio + " --text-file " + (dir / "odd.txt").string() + " -o " + out,
       (dir / "odd.txt").string() + ": unknown character U+2603"},
      {"align " + audio + " --text 'front center' --keep " + dir.string() + " -o " + out, "applies only to --evaluate"},
      // A second output that cannot be written: the first is not left behind.
      {"align " + audio + " --text 'front center' -o " + out + " -o /proc/articula_cannot.tsv", "cannot write"},
  };
  for (const auto& [args, says] : cases) {
    auto r = RunCli(args, dir);
    EXPECT_EQ(r.code, 2) << args << "\n" << r.err;
    EXPECT_NE(r.err.find("articula align: error: "), std::string::npos) << args;
    EXPECT_NE(r.err.find(says), std::string::npos) << args << "\n" << r.err;
    EXPECT_FALSE(fs::exists(out)) << args;
  }
  // Nor any temporary.
  for (const auto& f : fs::directory_iterator(dir))
    EXPECT_EQ(f.path().string().find(".tmp"), std::string::npos) << f.path();
}

TEST(AlignCli, PartialWritesTheBestPartialResult) {
  REQUIRE_TOOLS();
  const fs::path dir = Scratch("partial");
  const fs::path out = dir / "partial.json";
  auto r = RunCli(std::string("align ") + kFrontCenter + " --text 'front' --partial -o " + out.string(), dir);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("partial result written"), std::string::npos) << r.err;
  const std::string json = Slurp(out);
  EXPECT_NE(json.find("\"complete\": false"), std::string::npos) << json;
  EXPECT_NE(json.find("\"text\": \"front\""), std::string::npos) << json;
  EXPECT_NE(json.find("is in no word of the text"), std::string::npos) << json;
}

// A session of the virtual rig: its audio aligned with its transcript, and
// each 3D frame labelled. Festival made the speech, so the truth is known:
// frames away from a phone boundary must carry the phone said then.
TEST(AlignCli, ASessionsFramesGetTheirPhones) {
  REQUIRE_TOOLS();
  if (std::system("command -v festival >/dev/null 2>&1") != 0) GTEST_SKIP() << "festival not installed";
  const fs::path dir = Scratch("session");
  const fs::path session = dir / "s.mcap", truth = dir / "truth", labels = dir / "labels.tsv";
  auto sim = RunCli("simulate --text 'The birch canoe slid on the smooth planks.' --ground-truth " + truth.string() +
                        " --truth-every 1000 -o " + session.string(),
                    dir);
  ASSERT_EQ(sim.code, 0) << sim.err;
  auto r = RunCli("align " + session.string() + " -o " + labels.string() + " -o " + (dir / "s.TextGrid").string(), dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("8 of 8 words aligned"), std::string::npos) << r.out;
  // The truth: Festival's phones in session time.
  std::vector<speech::Phone> phones;
  {
    std::ifstream in(truth / "phones.csv");
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
      std::stringstream f(line);
      std::string name, a, b;
      std::getline(f, name, ',');
      std::getline(f, a, ',');
      std::getline(f, b, ',');
      phones.push_back({name, std::stod(a), std::stod(b)});
    }
  }
  ASSERT_GT(phones.size(), 20u);
  std::ifstream in(labels);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "frame\ttime_ns\tphone\tviseme\tword");
  int frames = 0, judged = 0, right = 0;
  while (std::getline(in, line)) {
    std::stringstream f(line);
    std::string index, time_ns, phone;
    std::getline(f, index, '\t');
    std::getline(f, time_ns, '\t');
    std::getline(f, phone, '\t');
    EXPECT_EQ(std::stoi(index), frames);
    // 5 exposures at 200 Hz: the middle one is 10 ms after the first.
    EXPECT_EQ(std::stoll(time_ns), frames * 25'000'000LL + 10'000'000LL);
    ++frames;
    const double t = std::stoll(time_ns) * 1e-9;
    for (const speech::Phone& p : phones) {
      // Frames within 30 ms of a boundary may fall either side (the target
      // puts 90 % of boundaries within 30 ms).
      if (t < p.start_s + 0.03 || t >= p.end_s - 0.03) continue;
      ++judged;
      right += speech::FestivalToArpabet(p.name) == phone;
    }
  }
  // Every 3D frame the session has, as `simulate` counted them.
  EXPECT_NE(sim.out.find("(" + std::to_string(frames) + " 3D frames"), std::string::npos) << frames << "\n" << sim.out;
  EXPECT_GT(frames, 115);  // 3.0 s of speech at 40 a second
  ASSERT_GT(judged, 40);   // about half the frames are 30 ms clear of a boundary
  // Some phones are pronounced differently (Festival's "aa" in "on" is the
  // dictionary's AO): most, not all, frames agree.
  EXPECT_GE(static_cast<double>(right) / judged, 0.85) << right << " of " << judged;
  std::printf("session: %d of %d frames clear of a boundary carry Festival's phone\n", right, judged);
}

}  // namespace
}  // namespace articula
