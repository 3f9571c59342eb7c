#include "pipeline/speech/text_words.h"

#include <algorithm>
#include <cstdio>

namespace articula::speech {

namespace {

// Decodes one UTF-8 character at s[i]; returns its length, 0 if invalid.
size_t DecodeUtf8(std::string_view s, size_t i, char32_t* cp) {
  const auto b = [&](size_t k) { return static_cast<unsigned char>(s[i + k]); };
  const unsigned char c = b(0);
  size_t n = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xE ? 3 : (c >> 3) == 0x1E ? 4 : 0;
  if (n == 0 || i + n > s.size()) return 0;
  char32_t v = n == 1 ? c : n == 2 ? (c & 0x1F) : n == 3 ? (c & 0x0F) : (c & 0x07);
  for (size_t k = 1; k < n; ++k) {
    if ((b(k) >> 6) != 0x2) return 0;
    v = (v << 6) | (b(k) & 0x3F);
  }
  static constexpr char32_t kMin[] = {0, 0, 0x80, 0x800, 0x10000};
  if (v < kMin[n] || v > 0x10FFFF || (v >= 0xD800 && v <= 0xDFFF)) return 0;
  *cp = v;
  return n;
}

bool IsLetter(char32_t c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= 0xC0 && c <= 0x24F && c != 0xD7 && c != 0xF7);
}
bool IsDigit(char32_t c) { return c >= '0' && c <= '9'; }
bool IsApostrophe(char32_t c) { return c == '\'' || c == 0x2019; }
bool IsSpace(char32_t c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v' || c == 0xA0; }
bool IsPunctuation(char32_t c) {
  switch (c) {
    case '.': case ',': case ';': case ':': case '!': case '?': case '"': case '(': case ')': case '[': case ']':
    case '{': case '}': case '/': case '-': case '*': case '_':
    case 0x2018: case 0x201C: case 0x201D: case 0x2013: case 0x2014: case 0x2026: case 0xAB: case 0xBB:
      return true;
    default:
      return false;
  }
}

std::string CodePoint(char32_t c) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "U+%04X", static_cast<unsigned>(c));
  return buf;
}

}  // namespace

Expected<std::vector<TextWord>> SplitWords(std::string_view text) {
  std::vector<TextWord> words;
  TextWord current;
  bool in_word = false;
  const auto finish = [&] {
    if (!in_word) return;
    // Apostrophes and hyphens at a word's edges are quotes and dashes.
    while (!current.key.empty() && (current.key.back() == '\'' || current.key.back() == '-')) {
      current.key.pop_back();
      const size_t cut = current.text.back() == '\'' || current.text.back() == '-' ? 1 : 3;  // U+2019 is 3 bytes
      current.text.erase(current.text.size() - std::min(cut, current.text.size()));
    }
    if (!current.key.empty()) words.push_back(current);
    current = TextWord();
    in_word = false;
  };
  const auto spoken = [&](const char* word, size_t at) {
    finish();
    words.push_back({word, word, at});
  };
  for (size_t i = 0; i < text.size();) {
    char32_t c = 0;
    const size_t n = DecodeUtf8(text, i, &c);
    if (n == 0) return Status::Error("text: not UTF-8 at byte " + std::to_string(i));
    const std::string_view bytes = text.substr(i, n);
    if (IsLetter(c) || IsDigit(c) || (in_word && (IsApostrophe(c) || c == '-'))) {
      if (!in_word) current.offset = i;
      in_word = true;
      current.text += bytes;
      if (c < 0x80)
        current.key += static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
      else if (c == 0x2019)
        current.key += '\'';
      else
        current.key += bytes;  // Latin letters stay as written, for the fallback pronouncer
    } else if (c == '&') {
      spoken("and", i);
    } else if (c == '%') {
      spoken("percent", i);
    } else if (IsSpace(c) || IsPunctuation(c) || IsApostrophe(c)) {
      finish();
    } else {
      std::string shown;
      if (c >= 0x20 && c != 0x7F) {
        shown = " '";
        shown.append(bytes);
        shown.push_back('\'');
      }
      return Status::Error("text: unknown character " + CodePoint(c) + shown + " at byte " + std::to_string(i) +
                           " (expected English words: letters, digits, apostrophes, hyphens, white space and "
                           "punctuation)");
    }
    i += n;
  }
  finish();
  if (words.empty()) return Status::Error("text: empty (no words to align)");
  return words;
}

}  // namespace articula::speech
