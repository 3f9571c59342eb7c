// Forced alignment with the real PocketSphinx en-us model on real human
// speech: the alsa-utils channel-test recordings, whose words are known
// (pipeline/speech/aligner.h). Festival ground truth is in
// tests/cli/align_cli_test.cc.
#include "pipeline/speech/aligner.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "pipeline/io/wav_io.h"
#include "pipeline/speech/resample.h"
#include "pipeline/speech/transcript_alignment.h"

namespace articula::speech {
namespace {

constexpr const char* kSounds = "/usr/share/sounds/alsa";

struct Recording {
  const char* file;
  const char* words;
};
constexpr Recording kRecordings[] = {
    {"Front_Center", "front center"}, {"Front_Left", "front left"}, {"Front_Right", "front right"},
    {"Rear_Center", "rear center"},   {"Rear_Left", "rear left"},   {"Rear_Right", "rear right"},
    {"Side_Left", "side left"},       {"Side_Right", "side right"}};

class AlignerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists(std::string(kSounds) + "/Front_Center.wav"))
      GTEST_SKIP() << kSounds << " missing (deploy/install-deps.sh installs alsa-utils)";
    auto a = Aligner::Create();
    ASSERT_TRUE(a) << a.message();
    aligner_ = std::move(*a);
  }
  static std::vector<int16_t> Load(const std::string& name) {
    auto a = io::ReadAudio(std::string(kSounds) + "/" + name + ".wav");
    EXPECT_TRUE(a) << a.message();
    auto m = ToMono(*a);
    EXPECT_TRUE(m) << m.message();
    return m ? *m : std::vector<int16_t>();
  }
  std::unique_ptr<Aligner> aligner_;
};

// The tiers are consistent: phones cover [0, duration] on the 10 ms grid
// without gaps, words are their phones' span, in order.
void ExpectConsistent(const Alignment& a) {
  ASSERT_FALSE(a.phones.empty());
  EXPECT_EQ(a.phones.front().start_s, 0);
  EXPECT_NEAR(a.phones.back().end_s, a.duration_s, 1e-9);
  for (size_t i = 1; i < a.phones.size(); ++i) {
    EXPECT_EQ(a.phones[i].start_s, a.phones[i - 1].end_s) << i;
    EXPECT_GT(a.phones[i].end_s, a.phones[i].start_s) << i;
  }
  for (size_t i = 0; i < a.words.size(); ++i) {
    const AlignedWord& w = a.words[i];
    ASSERT_GE(w.first_phone, 0);
    EXPECT_EQ(w.start_s, a.phones[w.first_phone].start_s);
    EXPECT_EQ(w.end_s, a.phones[w.first_phone + w.phone_count - 1].end_s);
    for (int p = w.first_phone; p < w.first_phone + w.phone_count; ++p) EXPECT_EQ(a.phones[p].word, static_cast<int>(i));
    if (i > 0) {
      EXPECT_GE(w.start_s, a.words[i - 1].end_s);
    }
  }
}

TEST_F(AlignerTest, EveryWordOfTheAlsaRecordingsInOrder) {
  for (const Recording& r : kRecordings) {
    const auto audio = Load(r.file);
    auto a = aligner_->Align(audio, r.words);
    ASSERT_TRUE(a) << r.file << ": " << a.message();
    ExpectConsistent(*a);
    ASSERT_EQ(a->words.size(), 2u) << r.file;
    for (const AlignedWord& w : a->words) {
      EXPECT_TRUE(w.matched) << r.file << " " << w.text << " fit " << w.fit_per_frame;
      // A spoken word lasts over 0.2 s; these are said slowly, each over 0.4 s.
      EXPECT_GT(w.end_s - w.start_s, 0.3) << r.file << " " << w.text;
      EXPECT_EQ(w.source, "dictionary");
    }
    // The speaker pauses between the two words (0.2-0.3 s in every file).
    EXPECT_GT(a->words[1].start_s - a->words[0].end_s, 0.1) << r.file;
    EXPECT_TRUE(a->unaligned_words.empty());
  }
}

TEST_F(AlignerTest, AWrongTextFailsWithThePartialResult) {
  const auto audio = Load("Front_Center");
  Alignment partial;
  auto a = aligner_->Align(audio, "side right", &partial);
  ASSERT_FALSE(a);
  EXPECT_NE(a.message().find("does not match the audio"), std::string::npos) << a.message();
  // Two wrong words on "side right": the partial result has both, and the
  // one that fits worst is marked.
  Alignment other;
  auto b = aligner_->Align(Load("Side_Right"), "front center", &other);
  ASSERT_FALSE(b);
  ASSERT_EQ(other.words.size(), 2u);
  EXPECT_EQ(other.words[0].text, "front");
  EXPECT_FALSE(other.words[1].matched) << other.words[1].fit_per_frame;
}

TEST_F(AlignerTest, TextLongerThanTheAudioCanHold) {
  const auto audio = Load("Front_Center");  // 1.43 s
  auto a = aligner_->Align(audio, "front center and then a whole sentence more than one and a half seconds can hold");
  ASSERT_FALSE(a);
  EXPECT_NE(a.message().find("shorter than its text can be spoken in"), std::string::npos) << a.message();
  // Unless the recording may stop mid-sentence: then the words said are aligned.
  auto cut = aligner_->Align(audio, "front center and then some", nullptr, TextEnd::kMayRunPastAudio);
  ASSERT_TRUE(cut) << cut.message();
  ASSERT_GE(cut->words.size(), 2u);
  EXPECT_EQ(cut->words[0].text, "front");
  EXPECT_EQ(cut->words[1].text, "center");
  EXPECT_EQ(cut->words.size() + cut->unaligned_words.size(), 5u);
}

TEST_F(AlignerTest, BadTextIsAnError) {
  const auto audio = Load("Front_Center");
  auto empty = aligner_->Align(audio, " . ");
  ASSERT_FALSE(empty);
  EXPECT_NE(empty.message().find("empty"), std::string::npos);
  auto odd = aligner_->Align(audio, "front \xe2\x82\xac center");  // the euro sign
  ASSERT_FALSE(odd);
  EXPECT_NE(odd.message().find("U+20AC"), std::string::npos) << odd.message();
  auto none = aligner_->Align(std::vector<int16_t>(), "front");
  ASSERT_FALSE(none);
}

TEST_F(AlignerTest, PhoneticModeWithoutText) {
  const auto audio = Load("Front_Center");
  auto a = aligner_->RecognizePhones(audio);
  ASSERT_TRUE(a) << a.message();
  EXPECT_FALSE(a->from_text);
  EXPECT_TRUE(a->words.empty());
  ExpectConsistent(*a);
  int speech = 0;
  for (const AlignedPhone& p : a->phones) speech += p.phone != "SIL";
  // "front center" is 10 phones; a free phone loop finds about as many.
  EXPECT_GE(speech, 6);
  EXPECT_LE(speech, 16);
}

// A long recording is aligned in windows (here 6 s, to keep the test
// short) and must give what one pass over all of it gives: the eight
// recordings one after another, each followed by 0.5 s of silence, 15.5 s
// in all, so a window boundary falls inside several of them.
TEST_F(AlignerTest, LongRecordingsAlignInPieces) {
  std::vector<int16_t> all;
  std::string text;
  for (const Recording& r : kRecordings) {
    const auto audio = Load(r.file);
    all.insert(all.end(), audio.begin(), audio.end());
    all.resize(all.size() + 8000, 0);
    text += std::string(r.words) + ". ";
  }
  AlignerOptions o;
  o.max_piece_s = 6;
  o.piece_guard_s = 2;
  auto windowed = Aligner::Create(o);
  ASSERT_TRUE(windowed) << windowed.message();
  auto pieces = (*windowed)->Align(all, text);
  ASSERT_TRUE(pieces) << pieces.message();
  ExpectConsistent(*pieces);
  AlignerOptions one_pass;
  one_pass.max_piece_s = 60;
  auto whole = Aligner::Create(one_pass);
  ASSERT_TRUE(whole) << whole.message();
  auto once = (*whole)->Align(all, text);
  ASSERT_TRUE(once) << once.message();
  ASSERT_EQ(pieces->words.size(), 16u);
  ASSERT_EQ(once->words.size(), 16u);
  double worst = 0;
  for (size_t w = 0; w < 16; ++w) {
    const AlignedWord& got = pieces->words[w];
    const AlignedWord& want = once->words[w];
    EXPECT_EQ(got.text, want.text);
    EXPECT_TRUE(got.matched) << got.text;
    // The same speech at the same place: within 3 frames (30 ms). A window
    // normalises its cepstra by its own mean, which moves an ambiguous
    // boundary (r into a vowel) by a frame or two.
    EXPECT_NEAR(got.start_s, want.start_s, 0.03) << w << " " << got.text;
    EXPECT_NEAR(got.end_s, want.end_s, 0.03) << w << " " << got.text;
    worst = std::max({worst, std::abs(got.start_s - want.start_s), std::abs(got.end_s - want.end_s)});
  }
  std::printf("windows of 6 s against one pass over 15.5 s: worst word boundary %.0f ms apart\n", 1000 * worst);
}

// Two recordings one after the other with 0.5 s of silence after each
// (0-1.43 s "front center", 1.93-3.24 s "rear left"), 3.74 s in all.
std::vector<int16_t> TwoRecordings(const std::vector<int16_t>& first, const std::vector<int16_t>& second) {
  std::vector<int16_t> all(first);
  all.resize(all.size() + 8000, 0);
  all.insert(all.end(), second.begin(), second.end());
  all.resize(all.size() + 8000, 0);
  return all;
}

TEST_F(AlignerTest, TranscriptEntriesAlignOnTheirOwnStretches) {
  const auto audio = TwoRecordings(Load("Front_Center"), Load("Rear_Left"));
  auto r = AlignTranscript(*aligner_, audio,
                           {{"front center", 0, 1.43}, {"rear left", 1.93, 3.24}, {"side right", 5, 6}});
  ASSERT_TRUE(r) << r.message();
  ExpectConsistent(r->alignment);
  EXPECT_TRUE(r->problems.empty());
  ASSERT_EQ(r->alignment.words.size(), 4u);
  EXPECT_EQ(r->alignment.words[2].text, "rear");
  // "rear" starts where its recording does, not in the first one's stretch.
  EXPECT_NEAR(r->alignment.words[2].start_s, 1.93, 0.06);
  // The session was cut before the third entry: its words are listed, not lost.
  EXPECT_EQ(r->alignment.unaligned_words, (std::vector<std::string>{"side", "right"}));
  ASSERT_EQ(r->warnings.size(), 1u);
  EXPECT_NE(r->warnings[0].find("entry 3 (5.00 s to 6.00 s) is outside the recorded audio"), std::string::npos)
      << r->warnings[0];
}

TEST_F(AlignerTest, OverlappingEntriesKeepTimeOrder) {
  const auto audio = TwoRecordings(Load("Front_Center"), Load("Rear_Left"));
  // Entry 2 lies inside entry 1's time and leaves itself no audio; the
  // others still align, in order, and the tiers stay contiguous.
  auto r = AlignTranscript(*aligner_, audio,
                           {{"front center", 0, 3.24}, {"front", 0.1, 0.2}, {"rear left", 1.9, 3.24}});
  ASSERT_TRUE(r) << r.message();
  ExpectConsistent(r->alignment);
  ASSERT_EQ(r->alignment.words.size(), 4u);
  EXPECT_EQ(r->alignment.words[3].text, "left");
  ASSERT_EQ(r->problems.size(), 1u);
  EXPECT_NE(r->problems[0].find("entry 2"), std::string::npos) << r->problems[0];
  EXPECT_NE(r->problems[0].find("no audio of its own"), std::string::npos) << r->problems[0];
  EXPECT_EQ(r->alignment.unaligned_words, (std::vector<std::string>{"front"}));
  auto backwards = AlignTranscript(*aligner_, audio, {{"front center", 1.0, 0.5}});
  ASSERT_FALSE(backwards);
  EXPECT_NE(backwards.message().find("ends (0.50 s) before it starts (1.00 s)"), std::string::npos);
}

}  // namespace
}  // namespace articula::speech
