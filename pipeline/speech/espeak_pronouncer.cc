#include "pipeline/speech/espeak_pronouncer.h"

#include <espeak-ng/speak_lib.h>

#include <mutex>
#include <utility>

namespace articula::speech {

namespace {

struct IpaRule {
  std::string_view ipa;
  std::string_view arpabet;  // space-separated phones, "" to drop the symbol
};

// Longest first where one symbol starts another (iː before i, eɪ before e).
constexpr IpaRule kIpaRules[] = {
    // r-coloured vowels and vowel + r as espeak-ng's en-us writes them
    {"ɜːɹ", "ER"}, {"ɜː", "ER"}, {"ɜ", "ER"}, {"ɝ", "ER"}, {"ɚ", "ER"},
    {"ɑːɹ", "AA R"}, {"oːɹ", "AO R"}, {"ɔːɹ", "AO R"},
    // diphthongs
    {"eɪ", "EY"}, {"aɪ", "AY"}, {"ɔɪ", "OY"}, {"aʊ", "AW"}, {"oʊ", "OW"}, {"əʊ", "OW"},
    {"ɪə", "IH AH"}, {"ʊə", "UH AH"}, {"eə", "EH"}, {"ɛə", "EH"},
    // monophthongs
    {"ɑː", "AA"}, {"ɑ", "AA"}, {"ɒ", "AA"}, {"æ", "AE"}, {"a", "AE"}, {"ʌ", "AH"}, {"ə", "AH"}, {"ɐ", "AH"},
    {"ɔː", "AO"}, {"ɔ", "AO"}, {"oː", "AO"}, {"o", "OW"}, {"ɵ", "OW"}, {"ɛ", "EH"}, {"e", "EH"},
    {"ɪ", "IH"}, {"ᵻ", "IH"}, {"ɨ", "IH"}, {"iː", "IY"}, {"i", "IY"}, {"ʊ", "UH"}, {"uː", "UW"}, {"u", "UW"},
    // syllabic consonants
    {"l̩", "AH L"}, {"n̩", "AH N"}, {"m̩", "AH M"},
    // consonants
    {"tʃ", "CH"}, {"dʒ", "JH"}, {"p", "P"}, {"b", "B"}, {"t", "T"}, {"d", "D"}, {"k", "K"}, {"ɡ", "G"}, {"g", "G"},
    {"f", "F"}, {"v", "V"}, {"θ", "TH"}, {"ð", "DH"}, {"s", "S"}, {"z", "Z"}, {"ʃ", "SH"}, {"ʒ", "ZH"},
    {"h", "HH"}, {"ç", "HH"}, {"x", "K"}, {"m", "M"}, {"n", "N"}, {"ŋ", "NG"}, {"l", "L"}, {"ɫ", "L"},
    {"ɹ", "R"}, {"r", "R"}, {"ɾ", "T"}, {"ʔ", "T"}, {"w", "W"}, {"ʍ", "W"}, {"j", "Y"},
    // marks: primary and secondary stress, length, syllable break, ties, word gaps
    {"ˈ", ""}, {"ˌ", ""}, {"ː", ""}, {"ˑ", ""}, {".", ""}, {"͡", ""}, {"‿", ""}, {" ", ""}, {"-", ""}, {"_", ""},
    {"ʲ", ""}, {"\n", ""}};

}  // namespace

Expected<Pronunciation> IpaToArpabet(std::string_view ipa) {
  Pronunciation out;
  const std::string_view whole = ipa;
  while (!ipa.empty()) {
    const IpaRule* best = nullptr;
    for (const IpaRule& r : kIpaRules)
      if (ipa.substr(0, r.ipa.size()) == r.ipa && (!best || r.ipa.size() > best->ipa.size())) best = &r;
    if (!best) {
      // Combining diacritics (U+0300-U+036F: two bytes 0xCC/0xCD ..) change no phone.
      const auto c = static_cast<unsigned char>(ipa[0]);
      if ((c == 0xCC || c == 0xCD) && ipa.size() >= 2) {
        ipa.remove_prefix(2);
        continue;
      }
      size_t n = 1;
      while (n < ipa.size() && (static_cast<unsigned char>(ipa[n]) & 0xC0) == 0x80) ++n;
      return Status::Error("IPA symbol '" + std::string(ipa.substr(0, n)) + "' in '" + std::string(whole) +
                           "' has no ARPAbet phone in the espeak-ng table");
    }
    for (size_t a = 0; a < best->arpabet.size();) {
      size_t b = best->arpabet.find(' ', a);
      if (b == std::string_view::npos) b = best->arpabet.size();
      out.emplace_back(best->arpabet.substr(a, b - a));
      a = b + 1;
    }
    ipa.remove_prefix(best->ipa.size());
  }
  if (out.empty()) return Status::Error("IPA '" + std::string(whole) + "' has no phones");
  return out;
}

Expected<Pronunciation> EspeakPronounce(std::string_view word) {
  static std::mutex mutex;
  static int init = 0;  // 0 not tried, 1 ready, -1 failed
  const std::lock_guard<std::mutex> lock(mutex);
  if (init == 0) {
    const int rate = espeak_Initialize(AUDIO_OUTPUT_SYNCHRONOUS, 0, nullptr, espeakINITIALIZE_DONT_EXIT);
    init = rate > 0 && espeak_SetVoiceByName("en-us") == EE_OK ? 1 : -1;
  }
  const std::string w(word);
  if (init < 0)
    return Status::Error("'" + w + "' is not in the dictionary and espeak-ng (the fallback pronouncer) cannot start " +
                         "(Debian's libespeak-ng1 and espeak-ng-data install it)");
  std::string ipa;
  const void* text = w.c_str();
  while (text != nullptr) {
    const char* ph = espeak_TextToPhonemes(&text, espeakCHARS_UTF8, espeakPHONEMES_IPA);
    if (ph == nullptr) break;
    ipa += ph;
  }
  auto pron = IpaToArpabet(ipa);
  if (!pron) return Status::Error("'" + w + "' is not in the dictionary and its espeak-ng pronunciation failed: " + pron.message());
  return pron;
}

}  // namespace articula::speech
