// Phones to viseme classes (mouth shapes), read from a table file: lines
// "PHONE<TAB>CLASS" ('#' comments), every one of the 39 ARPAbet phones and
// SIL exactly once. Two tables are built in (pipeline/speech/visemes/):
// "phones", one class per phone (40, as the method uses), and
// "lipsync15", the 15 mouth shapes of lip-sync tools. Classes are numbered
// in order of first appearance in the table.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "pipeline/core/status.h"

namespace articula::speech {

class VisemeTable {
 public:
  // A built-in table's name ("phones", "lipsync15") or a table file's path.
  static Expected<VisemeTable> Load(const std::string& name_or_path);
  // `name` names the table in errors; fails naming the line at fault, a
  // phone given twice, or the phones left out.
  static Expected<VisemeTable> Parse(std::string_view text, const std::string& name);
  static std::vector<std::string> BuiltinNames();

  // The class of an ARPAbet phone or SIL; -1 for anything else.
  int ClassOf(std::string_view phone) const;
  const std::string& ClassName(int index) const { return classes_[static_cast<size_t>(index)]; }
  const std::vector<std::string>& classes() const { return classes_; }
  const std::string& name() const { return name_; }

 private:
  std::string name_;
  std::vector<std::string> classes_;
  std::vector<int> class_of_;  // by index in kArpabetPhones, then SIL last
};

}  // namespace articula::speech
