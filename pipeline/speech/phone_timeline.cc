#include "pipeline/speech/phone_timeline.h"

#include <sstream>

namespace articula::speech {

Expected<std::vector<Phone>> ParseFestivalSegs(const std::string& text, const std::string& name) {
  std::istringstream in(text);
  std::string line;
  bool body = false;
  int line_no = 0;
  std::vector<Phone> phones;
  double previous_end = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!body) {
      body = line == "#";
      continue;
    }
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::istringstream ls(line);
    double end = 0;
    std::string colour, phone;
    if (!(ls >> end >> colour >> phone))
      return Status::Error(name + ": line " + std::to_string(line_no) + ": expected 'END_TIME COLOUR PHONE', got '" +
                           line + "'");
    if (end < previous_end)
      return Status::Error(name + ": line " + std::to_string(line_no) + ": phone '" + phone + "' ends at " +
                           std::to_string(end) + " s, before the previous phone's end");
    phones.push_back({phone, previous_end, end});
    previous_end = end;
  }
  if (!body) return Status::Error(name + ": not a Festival segment file (no '#' line ending the header)");
  if (phones.empty()) return Status::Error(name + ": no phones");
  return phones;
}

}  // namespace articula::speech
