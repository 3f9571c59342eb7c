#include "pipeline/speech/lexicon.h"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <sstream>

#include "pipeline/speech/table_lines.h"

#include "pipeline/speech/arpabet.h"

namespace articula::speech {

namespace {

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

int PhoneIndex(const std::string& arpabet) {
  for (size_t i = 0; i < kArpabetPhones.size(); ++i)
    if (arpabet == kArpabetPhones[i]) return static_cast<int>(i);
  return -1;
}

}  // namespace

std::string DefaultDictionaryPath() { return "/usr/share/pocketsphinx/model/en-us/cmudict-en-us.dict"; }

Expected<Lexicon> Lexicon::Load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    return Status::Error(path + ": cannot open pronunciation dictionary (Debian's pocketsphinx-en-us installs " +
                         DefaultDictionaryPath() + ")");
  std::stringstream buf;
  buf << in.rdbuf();
  return Parse(buf.str(), path);
}

Expected<Lexicon> Lexicon::Parse(std::string_view text, const std::string& name) {
  Lexicon lex;
  TableLines lines(text);
  size_t line_no = 0;
  std::vector<std::string> fields;
  while (lines.Next(&line_no, &fields)) {
    std::string word = fields[0];
    if (const size_t paren = word.find('('); paren != std::string::npos && paren > 0 && word.back() == ')')
      word.resize(paren);
    std::vector<uint8_t> phones;
    for (size_t f = 1; f < fields.size(); ++f) {
      const std::string& p = fields[f];
      const int i = PhoneIndex(NormalizeArpabet(p));
      if (i < 0)
        return Status::Error(name + ":" + std::to_string(line_no) + ": '" + p + "' in the pronunciation of '" + word +
                             "' is not an ARPAbet phone");
      phones.push_back(static_cast<uint8_t>(i));
    }
    if (phones.empty())
      return Status::Error(name + ":" + std::to_string(line_no) + ": '" + word + "' has no phones");
    auto& prons = lex.words_[Lower(word)];
    if (std::find(prons.begin(), prons.end(), phones) == prons.end()) prons.push_back(std::move(phones));
  }
  if (lex.words_.empty()) return Status::Error(name + ": no words (expected lines \"word PH PH ...\")");
  return lex;
}

std::vector<Pronunciation> Lexicon::Lookup(std::string_view word) const {
  std::vector<Pronunciation> out;
  const auto it = words_.find(Lower(word));
  if (it == words_.end()) return out;
  for (const auto& phones : it->second) {
    Pronunciation p;
    for (uint8_t i : phones) p.emplace_back(kArpabetPhones[i]);
    out.push_back(std::move(p));
  }
  return out;
}

}  // namespace articula::speech
