#include "pipeline/speech/viseme_table.h"

#include <algorithm>
#include <fstream>
#include <sstream>

#include "pipeline/speech/arpabet.h"
#include "pipeline/speech/table_lines.h"
#include "pipeline/speech/viseme_tables_builtin.h"

namespace articula::speech {

namespace {

int PhoneSlot(std::string_view phone) {
  for (size_t i = 0; i < kArpabetPhones.size(); ++i)
    if (phone == kArpabetPhones[i]) return static_cast<int>(i);
  return phone == kSilence ? static_cast<int>(kArpabetPhones.size()) : -1;
}

}  // namespace

std::vector<std::string> VisemeTable::BuiltinNames() {
  std::vector<std::string> names;
  for (const BuiltinVisemeTable& t : kBuiltinVisemeTables) names.emplace_back(t.name);
  return names;
}

Expected<VisemeTable> VisemeTable::Load(const std::string& name_or_path) {
  for (const BuiltinVisemeTable& t : kBuiltinVisemeTables)
    if (name_or_path == t.name) return Parse(t.text, t.name);
  std::ifstream in(name_or_path, std::ios::binary);
  if (!in) {
    std::string names;
    for (const std::string& n : BuiltinNames()) {
      if (!names.empty()) names += ", ";
      names += n;
    }
    return Status::Error(name_or_path + ": cannot open viseme table (expected a table file or one of: " + names + ")");
  }
  std::stringstream buf;
  buf << in.rdbuf();
  return Parse(buf.str(), name_or_path);
}

Expected<VisemeTable> VisemeTable::Parse(std::string_view text, const std::string& name) {
  VisemeTable t;
  t.name_ = name;
  t.class_of_.assign(kArpabetPhones.size() + 1, -1);
  TableLines lines(text);
  size_t line_no = 0;
  std::vector<std::string> fields;
  std::string_view line;
  while (lines.Next(&line_no, &fields, &line)) {
    const std::string at = name + ":" + std::to_string(line_no) + ": ";
    if (fields.size() != 2) return Status::Error(at + "expected \"PHONE<TAB>CLASS\", got '" + std::string(line) + "'");
    const std::string& phone = fields[0];
    const std::string& cls = fields[1];
    const int slot = PhoneSlot(phone);
    if (slot < 0) return Status::Error(at + "'" + phone + "' is not an ARPAbet phone or SIL");
    if (t.class_of_[static_cast<size_t>(slot)] >= 0) return Status::Error(at + "'" + phone + "' is given twice");
    auto it = std::find(t.classes_.begin(), t.classes_.end(), cls);
    if (it == t.classes_.end()) it = t.classes_.insert(t.classes_.end(), cls);
    t.class_of_[static_cast<size_t>(slot)] = static_cast<int>(it - t.classes_.begin());
  }
  std::string missing;
  for (size_t i = 0; i < t.class_of_.size(); ++i)
    if (t.class_of_[i] < 0) {
      if (!missing.empty()) missing += ' ';
      missing += i < kArpabetPhones.size() ? kArpabetPhones[i] : kSilence;
    }
  if (!missing.empty()) return Status::Error(name + ": no class for " + missing + " (every ARPAbet phone and SIL need one)");
  return t;
}

int VisemeTable::ClassOf(std::string_view phone) const {
  const int slot = PhoneSlot(phone);
  return slot < 0 ? -1 : class_of_[static_cast<size_t>(slot)];
}

}  // namespace articula::speech
