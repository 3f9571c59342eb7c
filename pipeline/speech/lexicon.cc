#include "pipeline/speech/lexicon.h"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <sstream>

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
  size_t line_no = 0;
  while (!text.empty()) {
    const size_t nl = text.find('\n');
    std::string_view line = text.substr(0, nl);
    text = nl == std::string_view::npos ? std::string_view() : text.substr(nl + 1);
    ++line_no;
    if (const size_t hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
    std::istringstream fields{std::string(line)};
    std::string word;
    if (!(fields >> word)) continue;
    if (const size_t paren = word.find('('); paren != std::string::npos && paren > 0 && word.back() == ')')
      word.resize(paren);
    std::vector<uint8_t> phones;
    for (std::string p; fields >> p;) {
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
