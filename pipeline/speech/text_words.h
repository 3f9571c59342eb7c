// The words of a text to align: split at white space and punctuation, with
// apostrophes ("don't", also U+2019) and inner hyphens ("x-ray") kept inside
// words, and "&" and "%" read as the words "and" and "percent". Letters may
// be ASCII or Latin (U+00C0-U+024F, e.g. "café"); digits make words too
// ("42", spoken by the fallback pronouncer). Anything else is refused, so a
// word is never dropped silently.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "pipeline/core/status.h"

namespace articula::speech {

struct TextWord {
  std::string text;   // as written
  std::string key;    // for the dictionary: ASCII lower case, ' for U+2019
  size_t offset = 0;  // byte offset in the text
};

// Fails on text that is not UTF-8, on a character that is neither a letter,
// digit, apostrophe, hyphen, white space nor punctuation (naming it, its
// code point and its position), and on text without words.
Expected<std::vector<TextWord>> SplitWords(std::string_view text);

}  // namespace articula::speech
