// A pronunciation dictionary in CMUdict's format, as PocketSphinx's en-us
// model ships it (cmudict-en-us.dict): "word PH PH ..." a line, alternative
// pronunciations as "word(2) ...", phones in ARPAbet (a stress digit, if
// any, is dropped). Words are looked up in lower case.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "pipeline/core/status.h"

namespace articula::speech {

using Pronunciation = std::vector<std::string>;  // ARPAbet phones

class Lexicon {
 public:
  // Fails, naming the file and line, on a line whose phones are not ARPAbet.
  static Expected<Lexicon> Load(const std::string& path);
  // From text in the same format; `name` names it in errors.
  static Expected<Lexicon> Parse(std::string_view text, const std::string& name);

  // Every pronunciation of `word` (any case), in the file's order, without
  // duplicates; empty when the word is not in the dictionary.
  std::vector<Pronunciation> Lookup(std::string_view word) const;
  size_t size() const { return words_.size(); }

 private:
  // Phones as indices into kArpabetPhones: CMUdict's 125,945 words (134,723
  // lines with the alternatives) fit in a few MB.
  std::unordered_map<std::string, std::vector<std::vector<uint8_t>>> words_;
};

// The en-us dictionary of Debian's pocketsphinx-en-us.
std::string DefaultDictionaryPath();

}  // namespace articula::speech
