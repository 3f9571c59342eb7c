// Splitting a text into the words to align (pipeline/speech/text_words.h).
#include "pipeline/speech/text_words.h"

#include <gtest/gtest.h>

namespace articula::speech {
namespace {

std::vector<std::string> Keys(std::string_view text) {
  auto w = SplitWords(text);
  EXPECT_TRUE(w) << w.message();
  std::vector<std::string> k;
  if (w)
    for (const TextWord& x : *w) k.push_back(x.key);
  return k;
}

TEST(TextWords, PunctuationSplitsAndApostrophesStay) {
  EXPECT_EQ(Keys("The birch canoe slid on the smooth planks."),
            (std::vector<std::string>{"the", "birch", "canoe", "slid", "on", "the", "smooth", "planks"}));
  EXPECT_EQ(Keys("It's easy, \"isn't it?\" (Yes!)"), (std::vector<std::string>{"it's", "easy", "isn't", "it", "yes"}));
  // A typographic apostrophe is the ASCII one; quotes around words are not part of them.
  EXPECT_EQ(Keys("don\u2019t 'quoted' \u2018single\u2019"), (std::vector<std::string>{"don't", "quoted", "single"}));
}

TEST(TextWords, HyphensInsideWordsAndDashesBetween) {
  EXPECT_EQ(Keys("an x-ray -- well-known \u2014 fine"), (std::vector<std::string>{"an", "x-ray", "well-known", "fine"}));
}

TEST(TextWords, SymbolsThatAreSpokenAndDigits) {
  EXPECT_EQ(Keys("salt & pepper, 50% off 42"), (std::vector<std::string>{"salt", "and", "pepper", "50", "percent", "off", "42"}));
}

TEST(TextWords, KeepsTheWrittenFormAndItsOffset) {
  auto w = SplitWords("  Caf\u00e9 CENTER");
  ASSERT_TRUE(w) << w.message();
  ASSERT_EQ(w->size(), 2u);
  EXPECT_EQ((*w)[0].text, "Caf\u00e9");
  EXPECT_EQ((*w)[0].key, "caf\u00e9");  // Latin letters stay as written for espeak-ng
  EXPECT_EQ((*w)[0].offset, 2u);
  EXPECT_EQ((*w)[1].text, "CENTER");
  EXPECT_EQ((*w)[1].key, "center");
  EXPECT_EQ((*w)[1].offset, 8u);  // 2 spaces + "Café" (5 bytes) + 1 space
}

TEST(TextWords, UnknownCharactersAreNamed) {
  auto w = SplitWords("front \xe4\xb8\xad center");  // U+4E2D
  ASSERT_FALSE(w);
  EXPECT_NE(w.message().find("U+4E2D"), std::string::npos) << w.message();
  EXPECT_NE(w.message().find("byte 6"), std::string::npos) << w.message();
  auto at = SplitWords("mail me @ home");
  ASSERT_FALSE(at);
  EXPECT_NE(at.message().find("U+0040 '@'"), std::string::npos) << at.message();
  auto control = SplitWords("a\x01z");
  ASSERT_FALSE(control);
  EXPECT_NE(control.message().find("U+0001 at byte 1"), std::string::npos) << control.message();
}

TEST(TextWords, BadUtf8AndEmptyTextAreErrors) {
  auto bad = SplitWords("ok \xc3(");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.message().find("not UTF-8 at byte 3"), std::string::npos) << bad.message();
  auto overlong = SplitWords("\xc0\xaf");
  ASSERT_FALSE(overlong);
  for (const char* empty : {"", "   ", "... -- !?"}) {
    auto e = SplitWords(empty);
    ASSERT_FALSE(e) << "'" << empty << "'";
    EXPECT_NE(e.message().find("empty"), std::string::npos) << e.message();
  }
}

}  // namespace
}  // namespace articula::speech
