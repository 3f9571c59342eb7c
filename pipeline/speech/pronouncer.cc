#include "pipeline/speech/pronouncer.h"

#include <algorithm>

#include "pipeline/speech/espeak_pronouncer.h"

namespace articula::speech {

const char* ToString(PronunciationSource source) {
  switch (source) {
    case PronunciationSource::kDictionary: return "dictionary";
    case PronunciationSource::kHyphenParts: return "dictionary (hyphen parts)";
    case PronunciationSource::kEspeak: return "espeak-ng";
  }
  return "?";
}

size_t PlannedWord::min_phones() const {
  size_t n = SIZE_MAX;
  for (const Pronunciation& p : pronunciations) n = std::min(n, p.size());
  return pronunciations.empty() ? 0 : n;
}

namespace {

// The first pronunciation of each part, joined; empty if a part is unknown.
Pronunciation FromHyphenParts(const Lexicon& lexicon, const std::string& key) {
  Pronunciation joined;
  size_t a = 0;
  while (a <= key.size()) {
    size_t b = key.find('-', a);
    if (b == std::string::npos) b = key.size();
    if (b > a) {
      const auto prons = lexicon.Lookup(key.substr(a, b - a));
      if (prons.empty()) return {};
      joined.insert(joined.end(), prons.front().begin(), prons.front().end());
    }
    a = b + 1;
  }
  return joined;
}

}  // namespace

Expected<std::vector<PlannedWord>> PronounceWords(const Lexicon& lexicon, const std::vector<TextWord>& words) {
  std::vector<PlannedWord> out;
  out.reserve(words.size());
  for (const TextWord& w : words) {
    PlannedWord p;
    p.word = w;
    p.pronunciations = lexicon.Lookup(w.key);
    if (p.pronunciations.empty() && w.key.find('-') != std::string::npos) {
      if (Pronunciation joined = FromHyphenParts(lexicon, w.key); !joined.empty()) {
        p.pronunciations.push_back(std::move(joined));
        p.source = PronunciationSource::kHyphenParts;
      }
    }
    if (p.pronunciations.empty()) {
      auto guess = EspeakPronounce(w.text);
      if (!guess) return Status::Error("word " + std::to_string(out.size() + 1) + ": " + guess.message());
      p.pronunciations.push_back(*guess);
      p.source = PronunciationSource::kEspeak;
    }
    out.push_back(std::move(p));
  }
  return out;
}

}  // namespace articula::speech
