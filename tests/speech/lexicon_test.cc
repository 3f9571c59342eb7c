// The pronunciation dictionary and the words-to-phones plan
// (pipeline/speech/lexicon.h, pronouncer.h).
#include "pipeline/speech/lexicon.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "pipeline/speech/pronouncer.h"

namespace articula::speech {
namespace {

TEST(Lexicon, ParsesAlternativesAndDropsStress) {
  auto lex = Lexicon::Parse("read R IY1 D\nread(2) R EH1 D\n# a comment\n\nREAD(3) R IY1 D\ntomato T AH0 M EY1 T OW2 # US\n",
                            "test.dict");
  ASSERT_TRUE(lex) << lex.message();
  EXPECT_EQ(lex->size(), 2u);
  const auto read = lex->Lookup("Read");
  ASSERT_EQ(read.size(), 2u);  // the third is a duplicate of the first
  EXPECT_EQ(read[0], (Pronunciation{"R", "IY", "D"}));
  EXPECT_EQ(read[1], (Pronunciation{"R", "EH", "D"}));
  EXPECT_EQ(lex->Lookup("TOMATO")[0], (Pronunciation{"T", "AH", "M", "EY", "T", "OW"}));
  EXPECT_TRUE(lex->Lookup("potato").empty());
}

TEST(Lexicon, ABadLineIsNamed) {
  auto lex = Lexicon::Parse("good G UH D\nbad B QQ D\n", "test.dict");
  ASSERT_FALSE(lex);
  EXPECT_NE(lex.message().find("test.dict:2"), std::string::npos) << lex.message();
  EXPECT_NE(lex.message().find("'QQ'"), std::string::npos) << lex.message();
  auto none = Lexicon::Parse("lonely\n", "x.dict");
  ASSERT_FALSE(none);
  EXPECT_NE(none.message().find("has no phones"), std::string::npos) << none.message();
  auto missing = Lexicon::Load("/nonexistent/cmudict.dict");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.message().find("/nonexistent/cmudict.dict"), std::string::npos);
}

class DefaultLexicon : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists(DefaultDictionaryPath()))
      GTEST_SKIP() << DefaultDictionaryPath() << " missing (deploy/install-deps.sh installs pocketsphinx-en-us)";
    auto l = Lexicon::Load(DefaultDictionaryPath());
    ASSERT_TRUE(l) << l.message();
    lex_ = std::move(*l);
  }
  std::optional<Lexicon> lex_;
};

TEST_F(DefaultLexicon, HasTheEnUsDictionary) {
  EXPECT_GT(lex_->size(), 125000u);  // 134,723 lines as the model ships CMUdict, 125,945 words once alternatives merge
  EXPECT_EQ(lex_->Lookup("birch")[0], (Pronunciation{"B", "ER", "CH"}));
  EXPECT_EQ(lex_->Lookup("canoe")[0], (Pronunciation{"K", "AH", "N", "UW"}));
  EXPECT_GE(lex_->Lookup("the").size(), 2u);  // DH AH and DH IY
}

TEST_F(DefaultLexicon, PlansHyphenPartsAndFallsBackToEspeak) {
  auto words = SplitWords("A well-gardened zorblat");
  ASSERT_TRUE(words) << words.message();
  auto plan = PronounceWords(*lex_, *words);
  ASSERT_TRUE(plan) << plan.message();
  ASSERT_EQ(plan->size(), 3u);
  EXPECT_EQ((*plan)[0].source, PronunciationSource::kDictionary);
  EXPECT_GE((*plan)[0].pronunciations.size(), 2u);  // AH and EY
  EXPECT_EQ((*plan)[0].min_phones(), 1u);
  EXPECT_EQ((*plan)[1].source, PronunciationSource::kHyphenParts);
  EXPECT_EQ((*plan)[1].pronunciations[0],
            (Pronunciation{"W", "EH", "L", "G", "AA", "R", "D", "AH", "N", "D"}));
  EXPECT_EQ((*plan)[2].source, PronunciationSource::kEspeak);
  EXPECT_EQ((*plan)[2].pronunciations[0], (Pronunciation{"Z", "AO", "R", "B", "L", "AE", "T"}));
}

}  // namespace
}  // namespace articula::speech
