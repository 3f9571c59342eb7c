// Pronunciations for words the dictionary lacks: espeak-ng's IPA mapped to
// ARPAbet (pipeline/speech/espeak_pronouncer.h).
#include "pipeline/speech/espeak_pronouncer.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

namespace articula::speech {
namespace {

TEST(IpaToArpabet, MapsEspeakNgEnUsOutput) {
  // As espeak-ng 1.51 (en-us) writes them.
  const std::pair<const char*, Pronunciation> cases[] = {
      {"dʒˈʌdʒ", {"JH", "AH", "JH"}},                          // judge
      {"θˈɔːtfəli", {"TH", "AO", "T", "F", "AH", "L", "IY"}},  // thoughtfully
      {"kæfˈeɪ", {"K", "AE", "F", "EY"}},                      // café
      {"fˈoːɹɾi tˈuː", {"F", "AO", "R", "T", "IY", "T", "UW"}},  // 42: a flap is T, as CMUdict writes "forty"
      {"ˈɛksɹˈeɪ", {"EH", "K", "S", "R", "EY"}},               // x-ray
      {"bˈɜːd", {"B", "ER", "D"}},                             // bird: ɜː(ɹ) is one ER
      {"ʃˈʊɡɚ", {"SH", "UH", "G", "ER"}},                      // sugar
      {"sˈɪŋɪŋ", {"S", "IH", "NG", "IH", "NG"}},
  };
  for (const auto& [ipa, arpabet] : cases) {
    auto p = IpaToArpabet(ipa);
    ASSERT_TRUE(p) << ipa << ": " << p.message();
    EXPECT_EQ(*p, arpabet) << ipa;
  }
}

TEST(IpaToArpabet, UnknownSymbolsAndNoPhonesAreErrors) {
  auto click = IpaToArpabet("kǃa");
  ASSERT_FALSE(click);
  EXPECT_NE(click.message().find("'ǃ'"), std::string::npos) << click.message();
  auto marks = IpaToArpabet("ˈˌ");
  ASSERT_FALSE(marks);
  EXPECT_NE(marks.message().find("no phones"), std::string::npos) << marks.message();
}

TEST(EspeakPronounce, CoinedWordsNamesAndNumbers) {
  auto z = EspeakPronounce("zorblat");
  ASSERT_TRUE(z) << z.message();
  EXPECT_EQ(*z, (Pronunciation{"Z", "AO", "R", "B", "L", "AE", "T"}));
  auto n = EspeakPronounce("1969");  // nineteen sixty-nine
  ASSERT_TRUE(n) << n.message();
  EXPECT_GE(n->size(), 10u);
  EXPECT_EQ(n->front(), "N");
}

// Levenshtein distance between phone strings.
size_t EditDistance(const Pronunciation& a, const Pronunciation& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diag = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

// The fallback on 2,000 dictionary words it was not written for: every one
// maps (no IPA symbol outside the table), and the phones mostly agree with
// CMUdict. Letter-to-sound rules for English get some 10 % of phones
// different from a hand-made dictionary (unstressed vowels, flaps); the
// table measured 10.7 % here. 15 % leaves room for espeak-ng's updates,
// while a broken table entry for a common phone costs several percent.
TEST(EspeakPronounce, AgreesWithTheDictionaryOnItsWords) {
  if (!std::filesystem::exists(DefaultDictionaryPath()))
    GTEST_SKIP() << DefaultDictionaryPath() << " missing (deploy/install-deps.sh installs pocketsphinx-en-us)";
  auto lex = Lexicon::Load(DefaultDictionaryPath());
  ASSERT_TRUE(lex) << lex.message();
  std::ifstream in(DefaultDictionaryPath());
  std::vector<std::string> words;
  for (std::string line; std::getline(in, line);) {
    const std::string w = line.substr(0, line.find(' '));
    if (w.find_first_not_of("abcdefghijklmnopqrstuvwxyz") == std::string::npos) words.push_back(w);
  }
  std::mt19937 rng(7);
  std::shuffle(words.begin(), words.end(), rng);
  size_t errors = 0, phones = 0;
  for (size_t i = 0; i < 2000; ++i) {
    auto p = EspeakPronounce(words[i]);
    ASSERT_TRUE(p) << p.message();
    size_t best = SIZE_MAX;
    const auto prons = lex->Lookup(words[i]);
    for (const Pronunciation& r : prons) best = std::min(best, EditDistance(*p, r));
    errors += best;
    phones += prons.front().size();
  }
  const double rate = static_cast<double>(errors) / static_cast<double>(phones);
  EXPECT_LT(rate, 0.15) << "phone error rate " << rate;
  std::printf("espeak-ng fallback vs CMUdict on 2000 words: phone error rate %.3f\n", rate);
}

}  // namespace
}  // namespace articula::speech
