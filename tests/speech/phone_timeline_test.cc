// Festival segment files to phone timelines.
#include <gtest/gtest.h>

#include "pipeline/speech/phone_timeline.h"

namespace articula::speech {
namespace {

TEST(PhoneTimeline, ParsesFestivalSegments) {
  auto p = ParseFestivalSegs("#\n0.2200 100 pau\n0.2569 100 dh\n0.3008 100 ax\n0.4109 100 b\n", "t.segs");
  ASSERT_TRUE(p) << p.message();
  ASSERT_EQ(p->size(), 4u);
  EXPECT_EQ((*p)[3].name, "b");
  EXPECT_DOUBLE_EQ((*p)[3].start_s, 0.3008);
  EXPECT_DOUBLE_EQ((*p)[3].end_s, 0.4109);
  EXPECT_DOUBLE_EQ((*p)[0].start_s, 0.0);
}

TEST(PhoneTimeline, ErrorsNameTheLine) {
  auto p = ParseFestivalSegs("#\n0.2 100 pau\n0.1 100 b\n", "t.segs");
  ASSERT_FALSE(p);
  EXPECT_NE(p.message().find("t.segs: line 3"), std::string::npos) << p.message();
  p = ParseFestivalSegs("#\n0.2 pau\n", "t.segs");
  ASSERT_FALSE(p);
  EXPECT_NE(p.message().find("expected 'END_TIME COLOUR PHONE'"), std::string::npos) << p.message();
  EXPECT_FALSE(ParseFestivalSegs("0.2 100 pau\n", "t.segs"));
  EXPECT_FALSE(ParseFestivalSegs("#\n", "t.segs"));
}

}  // namespace
}  // namespace articula::speech
