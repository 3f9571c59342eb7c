// The lines of a white-space separated table: the format of CMUdict and of
// the viseme tables. '#' starts a comment; blank lines are skipped; each
// line comes with its number, for errors.
#pragma once

#include <cstddef>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

namespace articula::speech {

class TableLines {
 public:
  explicit TableLines(std::string_view text) : rest_(text) {}

  // The next line with a field in it: its number, its fields and its text
  // (comment removed). False at the end.
  bool Next(size_t* number, std::vector<std::string>* fields, std::string_view* line = nullptr) {
    while (!rest_.empty()) {
      const size_t nl = rest_.find('\n');
      std::string_view l = rest_.substr(0, nl);
      rest_ = nl == std::string_view::npos ? std::string_view() : rest_.substr(nl + 1);
      ++number_;
      if (const size_t hash = l.find('#'); hash != std::string_view::npos) l = l.substr(0, hash);
      std::istringstream in{std::string(l)};
      fields->clear();
      for (std::string f; in >> f;) fields->push_back(std::move(f));
      if (fields->empty()) continue;
      *number = number_;
      if (line != nullptr) *line = l;
      return true;
    }
    return false;
  }

 private:
  std::string_view rest_;
  size_t number_ = 0;
};

}  // namespace articula::speech
