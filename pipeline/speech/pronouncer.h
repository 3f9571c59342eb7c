// Words to phones for alignment: every dictionary pronunciation of each
// word (the aligner picks the one spoken); for a word the dictionary lacks,
// its parts if it is hyphenated and they are all known ("well-known"),
// else espeak-ng's pronunciation. Each word says where its phones came from.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "pipeline/core/status.h"
#include "pipeline/speech/lexicon.h"
#include "pipeline/speech/text_words.h"

namespace articula::speech {

enum class PronunciationSource { kDictionary, kHyphenParts, kEspeak };
const char* ToString(PronunciationSource source);

struct PlannedWord {
  TextWord word;
  std::vector<Pronunciation> pronunciations;  // at least one
  PronunciationSource source = PronunciationSource::kDictionary;
  size_t min_phones() const;
};

// Fails, naming the word, only when neither the dictionary nor espeak-ng
// gives it phones.
Expected<std::vector<PlannedWord>> PronounceWords(const Lexicon& lexicon, const std::vector<TextWord>& words);

}  // namespace articula::speech
