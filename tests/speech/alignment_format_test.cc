// Alignments as files (pipeline/speech/alignment_format.h): Praat TextGrid,
// JSON and TSV, read back by Praat itself and by Python's json module.
#include "pipeline/speech/alignment_format.h"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

namespace articula::speech {
namespace {

// "Say "hi"" over 1 s: silence, two words, silence.
Alignment Example() {
  Alignment a;
  a.duration_s = 1.0;
  a.phones = {{"SIL", 0, 0.2, -1}, {"S", 0.2, 0.3, 0}, {"EY", 0.3, 0.45, 0}, {"HH", 0.45, 0.5, 1},
              {"AY", 0.5, 0.8, 1}, {"SIL", 0.8, 1.0, -1}};
  a.words = {{"Say", 0.2, 0.45, 1, 2, "dictionary", -12, true}, {"\"hi\"", 0.45, 0.8, 3, 2, "dictionary", -15, true}};
  return a;
}

std::string Read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream b;
  b << in.rdbuf();
  return b.str();
}

int Count(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST(AlignmentFormat, TextGridTiersCoverTheRecording) {
  const Alignment a = Example();
  auto visemes = VisemeTable::Load("lipsync15");
  ASSERT_TRUE(visemes) << visemes.message();
  AlignmentDocument doc;
  doc.alignment = &a;
  doc.visemes = &*visemes;
  const std::string tg = ToTextGrid(doc);
  EXPECT_EQ(tg.rfind("File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n", 0), 0u);
  EXPECT_NE(tg.find("size = 3\n"), std::string::npos);  // words, phones, visemes
  // words: silence, Say, "hi", silence (empty intervals fill the gaps)
  EXPECT_NE(tg.find("name = \"words\"\n        xmin = 0\n        xmax = 1\n        intervals: size = 4\n"),
            std::string::npos) << tg;
  EXPECT_NE(tg.find("text = \"\"\"hi\"\"\""), std::string::npos);  // Praat doubles quotes
  EXPECT_NE(tg.find("intervals: size = 6\n"), std::string::npos);   // the six phones
  // visemes: sil SS E kk aa sil; neighbours of one class merge (none here)
  EXPECT_EQ(Count(tg, "text = \"sil\""), 2);
  EXPECT_EQ(Count(tg, "xmin = 0.45\n"), 3);  // "hi", HH and kk start together
}

TEST(AlignmentFormat, PraatReadsIt) {
  if (std::system("command -v praat >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "praat not installed (deploy/install-deps.sh installs it for this test)";
  const Alignment a = Example();
  AlignmentDocument doc;
  doc.alignment = &a;
  const std::string dir = ::testing::TempDir();
  const std::string tg = dir + "/example.TextGrid", script = dir + "/read.praat", out = dir + "/praat.txt";
  ASSERT_TRUE(WriteAlignment(doc, tg).ok());
  std::ofstream(script) << "tg = Read from file: \"" << tg << "\"\n"
                        << "n = Get number of tiers\nwords = Get number of intervals: 1\n"
                        << "phones = Get number of intervals: 2\nw$ = Get label of interval: 1, 3\n"
                        << "t = Get start time of interval: 1, 3\nwriteInfoLine: n, \" \", words, \" \", phones, \" \", w$, \" \", t\n";
  ASSERT_EQ(std::system(("praat --run " + script + " > " + out + " 2>&1").c_str()), 0) << Read(out);
  EXPECT_EQ(Read(out), "2 4 6 \"hi\" 0.45\n");
}

TEST(AlignmentFormat, JsonAndTsvHoldTheSameIntervals) {
  const Alignment a = Example();
  auto visemes = VisemeTable::Load("phones");
  ASSERT_TRUE(visemes) << visemes.message();
  AlignmentDocument doc;
  doc.source = "say \"hi\".wav";
  doc.alignment = &a;
  doc.visemes = &*visemes;
  const std::string dir = ::testing::TempDir();
  const std::string json = dir + "/example.json", tsv = dir + "/example.tsv";
  ASSERT_TRUE(WriteAlignment(doc, json).ok());
  ASSERT_TRUE(WriteAlignment(doc, tsv).ok());
  const std::string check = "python3 -c \"import json,sys; d=json.load(open('" + json +
                            "')); assert [w['text'] for w in d['words']]==['Say','\\\"hi\\\"'], d; "
                            "assert len(d['phones'])==6 and d['phones'][4]['viseme']=='AY' and d['complete']; "
                            "assert abs(d['words'][1]['start_s']-0.45)<1e-9\"";
  EXPECT_EQ(std::system(check.c_str()), 0) << Read(json);
  const std::string t = Read(tsv);
  EXPECT_EQ(t.rfind("tier\tstart_s\tend_s\tlabel\nword\t0.2\t0.45\tSay\n", 0), 0u) << t;
  EXPECT_NE(t.find("phone\t0.45\t0.5\tHH\n"), std::string::npos) << t;
  EXPECT_EQ(Count(t, "\nphone\t"), 6);
}

TEST(AlignmentFormat, SessionTsvIsOneRowPerFrame) {
  const Alignment a = Example();
  auto visemes = VisemeTable::Load("lipsync15");
  ASSERT_TRUE(visemes) << visemes.message();
  // 40 Hz frames of 5 exposures at 200 Hz; the audio starts 0.1 s into the session.
  std::vector<FrameSpan> spans;
  for (uint64_t i = 0; i < 40; ++i)
    spans.push_back({i, static_cast<int64_t>(i) * 25'000'000, static_cast<int64_t>(i) * 25'000'000 + 20'000'000});
  const auto labels = LabelFrames(a, 100'000'000, spans, *visemes);
  ASSERT_EQ(labels.size(), 40u);
  EXPECT_EQ(labels[0].phone, "SIL");   // 10 ms: before the audio
  EXPECT_EQ(labels[12].phone, "S");    // 310 ms session = 210 ms audio
  EXPECT_EQ(labels[12].word, 0);
  EXPECT_EQ(labels[24].phone, "AY");   // 610 ms = 510 ms audio
  EXPECT_EQ(visemes->ClassName(labels[24].viseme), "aa");
  EXPECT_EQ(labels[39].phone, "SIL");  // 985 ms = 885 ms audio
  AlignmentDocument doc;
  doc.alignment = &a;
  doc.visemes = &*visemes;
  doc.frames = &labels;
  const std::string t = ToTsv(doc);
  EXPECT_EQ(t.rfind("frame\ttime_ns\tphone\tviseme\tword\n0\t10000000\tSIL\tsil\t\n", 0), 0u) << t;
  EXPECT_NE(t.find("\n12\t310000000\tS\tSS\tSay\n"), std::string::npos) << t;
  EXPECT_EQ(Count(t, "\n"), 41);
}

TEST(AlignmentFormat, UnknownExtensionIsRefused) {
  const Alignment a = Example();
  AlignmentDocument doc;
  doc.alignment = &a;
  const Status s = WriteAlignment(doc, ::testing::TempDir() + "/x.csv");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("expected .TextGrid, .json or .tsv"), std::string::npos) << s.message();
}

}  // namespace
}  // namespace articula::speech
