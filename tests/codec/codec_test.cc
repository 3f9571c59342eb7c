// Each codec decodes its own patterns (the projector image seen by an ideal
// camera aligned with it) back to the projector column, and refuses bad groups.
#include <cmath>
#include <cstdio>
#include <limits>

#include <gtest/gtest.h>

#include "pipeline/codec/codec_factory.h"
#include "pipeline/codec/gray_code.h"

namespace articula::codec {
namespace {

std::unique_ptr<Codec> Make(const std::string& name, cv::Size projector, int periods = 0, int bits = 10) {
  CodecOptions o;
  o.name = name;
  o.projector_size = projector;
  o.periods = periods;
  o.bits = bits;
  auto c = CreateCodec(o);
  EXPECT_TRUE(c) << c.message();
  return c ? std::move(*c) : nullptr;
}

struct Expectation {
  const char* name;
  int patterns;
  double max_column_error;  // px, from 8-bit pattern rounding (see below)
};

void PrintTo(const Expectation& e, std::ostream* os) { *os << e.name; }

// Rounding a pattern to 8 bits perturbs each frame by <= 0.5 level on a
// modulation B = 127.5: phase error <= sqrt(2/3) * 0.5 * sqrt(3) / 127.5 = 0.0055 rad,
// times pitch / 2 pi columns: ps3+2 (pitch 1824/8): 0.20; ps2x3 (1824/16): 0.10;
// ps3 (1824): 1.6. Gray code reports the stripe centre: 0.5 off exactly.
class OwnPatterns : public ::testing::TestWithParam<Expectation> {};

TEST_P(OwnPatterns, DecodeToTheirColumn) {
  const Expectation& e = GetParam();
  const cv::Size projector(1824, 4);
  auto codec = Make(e.name, projector);
  ASSERT_TRUE(codec);
  EXPECT_EQ(codec->PatternCount(), e.patterns);
  const std::vector<cv::Mat1b> patterns = codec->GeneratePatterns();
  ASSERT_EQ(static_cast<int>(patterns.size()), e.patterns);
  std::vector<cv::Mat> frames;
  for (const auto& p : patterns) {
    EXPECT_EQ(p.size(), projector);
    frames.push_back(p);
  }
  DecodedGroup out;
  ASSERT_TRUE(codec->Decode(frames, &out));
  double worst = 0;
  int valid = 0;
  for (int x = 0; x < projector.width; ++x) {
    if (!out.mask(2, x)) continue;
    ++valid;
    worst = std::max(worst, std::abs(static_cast<double>(out.column(2, x)) - x));
  }
  EXPECT_LE(worst, e.max_column_error);
  // Every column decodes except, for phase codecs, where a period order is
  // ambiguous at the wrap (a fraction of a column at each end).
  EXPECT_GE(valid, projector.width - 2);
}

INSTANTIATE_TEST_SUITE_P(AllCodecs, OwnPatterns,
                         ::testing::Values(Expectation{"ps3+2", 5, 0.20}, Expectation{"ps2x3", 6, 0.10},
                                           Expectation{"ps3", 3, 1.6}, Expectation{"gray", 12, 0.5}),
                         [](const auto& info) {
                           std::string n = info.param.name;
                           for (char& c : n)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return n;
                         });

TEST(GrayCode, MatchesTheScannerSequence) {
  // White, black, then the 10 most significant of 11 Gray bits, MSB first.
  auto codec = Make("gray", cv::Size(1824, 1));
  const auto p = codec->GeneratePatterns();
  ASSERT_EQ(p.size(), 12u);
  EXPECT_EQ(p[0](0, 100), 255);
  EXPECT_EQ(p[1](0, 100), 0);
  for (int x : {0, 1, 2, 3, 777, 1023, 1024, 1823}) {
    const unsigned gray = static_cast<unsigned>(x) ^ (static_cast<unsigned>(x) >> 1);
    for (int j = 0; j < 10; ++j) EXPECT_EQ(p[2 + j](0, x) != 0, ((gray >> (10 - j)) & 1u) != 0) << x << " bit " << j;
  }
  EXPECT_EQ(GrayCode::ColumnBits(1824), 11);
  EXPECT_EQ(GrayCode::ColumnBits(1024), 10);
}

TEST(GrayCode, ThresholdAndLitRuleFollowTheScanner) {
  // Pixel 0: white 120, black 100 (contrast 20: not above 20, masked).
  // Pixel 1: white 121 (contrast 21, decoded); a bit frame at 111 is closer
  // to white (121) than to black (100) and counts as lit; 129 is within the
  // consistency slack (6 + 21 / 8 = 8 levels above white).
  // Pixel 2: as pixel 1 but one bit frame at 130, brighter than white by more
  // than the slack: it saw another surface, masked.
  auto codec = Make("gray", cv::Size(1824, 1));
  std::vector<cv::Mat> frames;
  for (int i = 0; i < 12; ++i) frames.push_back(cv::Mat1b(1, 3, uint8_t{100}));
  frames[0] = cv::Mat1b(1, 3);
  frames[0].at<uint8_t>(0, 0) = 120;
  frames[0].at<uint8_t>(0, 1) = 121;
  frames[0].at<uint8_t>(0, 2) = 121;
  for (int x : {1, 2}) {
    frames[2].at<uint8_t>(0, x) = 111;  // Gray bits 1 1 0 ... 0 (MSB first)
    frames[3].at<uint8_t>(0, x) = 129;
    frames[4].at<uint8_t>(0, x) = 110;  // 110 - 100 = 10 < 121 - 110 = 11: still closer to black
  }
  frames[3].at<uint8_t>(0, 2) = 130;
  DecodedGroup out;
  ASSERT_TRUE(codec->Decode(frames, &out));
  EXPECT_EQ(out.mask(0, 0), 0);
  EXPECT_EQ(out.mask(0, 2), 0);
  ASSERT_EQ(out.mask(0, 1), 255);
  // Gray 1100000000 is binary 1000000000 = stripe 512, columns 1024-1025.
  EXPECT_FLOAT_EQ(out.column(0, 1), 1024.5f);
  EXPECT_FLOAT_EQ(out.quality(0, 1), 21.0f);
}

TEST(Codec, RefusesBadGroups) {
  auto codec = Make("ps3+2", cv::Size(1280, 800));
  std::vector<cv::Mat> four(4, cv::Mat1b(10, 10, uint8_t{0}));
  DecodedGroup out;
  Status s = codec->Decode(four, &out);
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("expected 5 frames, got 4"), std::string::npos) << s.message();

  std::vector<cv::Mat> mixed(5, cv::Mat1b(10, 10, uint8_t{0}));
  mixed[3] = cv::Mat1b(10, 12, uint8_t{0});
  s = codec->Decode(mixed, &out);
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("frame 3"), std::string::npos) << s.message();

  std::vector<cv::Mat> wrong_type(5, cv::Mat1b(10, 10, uint8_t{0}));
  wrong_type[1] = cv::Mat1f(10, 10, 0.0f);
  s = codec->Decode(wrong_type, &out);
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("frame 1 is not an 8-bit grey image"), std::string::npos) << s.message();
}

TEST(CodecFactory, NamesTheProblem) {
  CodecOptions o;
  o.projector_size = cv::Size(1824, 1140);
  o.name = "ps4";
  auto c = CreateCodec(o);
  ASSERT_FALSE(c);
  EXPECT_NE(c.message().find("unknown codec 'ps4'"), std::string::npos) << c.message();
  EXPECT_NE(c.message().find("ps3+2, ps2x3, ps3, gray"), std::string::npos) << c.message();
  o.name = "gray";
  o.bits = 12;
  c = CreateCodec(o);
  ASSERT_FALSE(c);
  EXPECT_NE(c.message().find("bits must be 1..11"), std::string::npos) << c.message();
  o.name = "ps2x3";
  o.bits = 10;
  o.periods = 2000;
  EXPECT_FALSE(CreateCodec(o));
  o.periods = 0;
  for (double t : {std::nan(""), std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()}) {
    o.threshold = t;  // a session's rig description said so: every pixel masked before
    c = CreateCodec(o);
    ASSERT_FALSE(c) << t;
    EXPECT_NE(c.message().find("threshold must be a finite number"), std::string::npos) << c.message();
  }
}

TEST(PhaseShift3Plus2, MostOfADesynchronisedGroupIsRejected) {
  // A group that starts one frame early or late breaks the relations between
  // the five frames (coarse amplitude equal to the fine one, period order an
  // integer), so most pixels are rejected. Per pixel that cannot be complete:
  // a group with the coarse pair swapped still decodes (mirrored), so a desync
  // must be caught from the frames' pattern indices (the sync stage), not here.
  auto codec = Make("ps3+2", cv::Size(1280, 4));
  auto p = codec->GeneratePatterns();
  std::vector<cv::Mat> good(p.begin(), p.end());
  DecodedGroup out;
  ASSERT_TRUE(codec->Decode(good, &out));
  const int good_valid = cv::countNonZero(out.mask.row(1));
  EXPECT_GE(good_valid, 1278);
  const std::vector<std::vector<cv::Mat>> bad = {{p[0], p[1], p[2], p[0], p[0]}, {p[1], p[2], p[3], p[4], p[0]},
                                                 {p[4], p[0], p[1], p[2], p[3]}, {p[0], p[1], p[2], p[4], p[3]}};
  for (size_t i = 0; i < bad.size(); ++i) {
    ASSERT_TRUE(codec->Decode(bad[i], &out));
    const int still = cv::countNonZero(out.mask.row(1));
    std::printf("corruption %zu: %d of %d columns still decode\n", i, still, good_valid);
    if (i == 1 || i == 2) {
      EXPECT_LT(still, good_valid / 2) << "group shifted by one frame";
    }
    if (i == 0) {
      EXPECT_LT(still, good_valid * 3 / 5) << "coarse pair replaced";
    }
  }
}

}  // namespace
}  // namespace articula::codec
