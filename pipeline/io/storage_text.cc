#include "pipeline/io/storage_text.h"

#include <vector>

namespace articula::io {

namespace {

size_t LineOf(std::string_view text, size_t pos) {
  size_t line = 1;
  for (size_t i = 0; i < pos && i < text.size(); ++i) line += text[i] == '\n' ? 1 : 0;
  return line;
}

Status TooDeep(std::string_view text, size_t pos, const std::string& name, int limit) {
  return Status::Error(name + ":" + std::to_string(LineOf(text, pos)) + ": nested deeper than " + std::to_string(limit) +
                       " levels (a calibration or config nests a few)");
}

Status CheckXml(std::string_view t, const std::string& name, int max_depth) {
  const auto cut = [&](size_t pos, const std::string& what) {
    return Status::Error(name + ":" + std::to_string(LineOf(t, pos)) + ": " + what + " is not closed (the file is cut off?)");
  };
  std::vector<std::string_view> open;
  bool root_seen = false;
  for (size_t i = 0; i < t.size(); ++i) {
    if (t[i] != '<') continue;
    const std::string_view rest = t.substr(i);
    if (rest.substr(0, 4) == "<!--") {
      const size_t end = t.find("-->", i + 4);
      if (end == std::string_view::npos) return cut(i, "a comment");
      i = end + 2;
      continue;
    }
    if (rest.substr(0, 9) == "<![CDATA[") {
      const size_t end = t.find("]]>", i + 9);
      if (end == std::string_view::npos) return cut(i, "a CDATA section");
      i = end + 2;
      continue;
    }
    if (rest.substr(0, 2) == "<?" || rest.substr(0, 2) == "<!") {
      const size_t end = t.find('>', i + 2);
      if (end == std::string_view::npos) return cut(i, "a declaration");
      i = end;
      continue;
    }
    const bool closing = rest.size() > 1 && rest[1] == '/';
    size_t j = i + (closing ? 2 : 1);
    const size_t name_begin = j;
    const auto name_char = [](char c) {
      return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == ':' ||
             c == '-' || c == '.';
    };
    while (j < t.size() && name_char(t[j])) ++j;
    const std::string_view tag = t.substr(name_begin, j - name_begin);
    if (tag.empty()) return Status::Error(name + ":" + std::to_string(LineOf(t, i)) + ": not valid XML: a '<' without a tag name");
    char quote = 0;  // attributes may hold '>' inside quotes
    for (; j < t.size(); ++j) {
      if (quote != 0) {
        if (t[j] == quote) quote = 0;
      } else if (t[j] == '"' || t[j] == '\'') {
        quote = t[j];
      } else if (t[j] == '>') {
        break;
      }
    }
    if (j >= t.size()) return cut(i, "the tag <" + std::string(tag.substr(0, 40)) + ">");
    const bool empty_element = !closing && t[j - 1] == '/';
    if (closing) {
      if (open.empty() || open.back() != tag) {
        std::string closes = "nothing";  // appended, not "<" + string: GCC 12 warns falsely (-Wrestrict) on that
        if (!open.empty()) {
          closes = "<";
          closes += open.back();
          closes += ">";
        }
        return Status::Error(name + ":" + std::to_string(LineOf(t, i)) + ": not valid XML: </" + std::string(tag.substr(0, 40)) +
                             "> closes " + closes);
      }
      open.pop_back();
    } else if (!empty_element) {
      if (open.empty() && root_seen)
        return Status::Error(name + ":" + std::to_string(LineOf(t, i)) + ": not valid XML: a second top-level element");
      open.push_back(tag);
      root_seen = true;
      if (static_cast<int>(open.size()) > max_depth) return TooDeep(t, i, name, max_depth);
    }
    i = j;
  }
  if (!open.empty()) return cut(t.size(), "the element <" + std::string(open.back()) + ">");
  if (!root_seen) return Status::Error(name + ": not valid XML: no element");
  return Status::Ok();
}

Status CheckYaml(std::string_view t, const std::string& name, int max_depth) {
  std::vector<size_t> indents;  // the block levels open above the current line
  int flow = 0;
  char quote = 0;
  size_t i = 0;
  while (i < t.size()) {
    const size_t line_begin = i;
    size_t end = t.find('\n', i);
    if (end == std::string_view::npos) end = t.size();
    const std::string_view line = t.substr(i, end - i);
    i = end + 1;
    size_t indent = 0;
    while (indent < line.size() && line[indent] == ' ') ++indent;
    if (quote == 0 && flow == 0 && indent < line.size() && line[indent] != '#' && line[indent] != '\r' &&
        line[indent] != '%' && line.substr(indent, 3) != "---") {
      while (!indents.empty() && indents.back() >= indent) indents.pop_back();
      indents.push_back(indent);
      int items = 0;  // "- - x" nests a sequence per dash
      for (size_t k = indent; k + 1 < line.size() && line[k] == '-' && line[k + 1] == ' ';) {
        ++items;
        k += 2;
        while (k < line.size() && line[k] == ' ') ++k;
      }
      if (static_cast<int>(indents.size()) + items > max_depth) return TooDeep(t, line_begin, name, max_depth);
    }
    for (size_t k = 0; k < line.size(); ++k) {
      const char c = line[k];
      if (quote != 0) {
        if (c == quote) quote = 0;
        continue;
      }
      if (c == '#' && (k == 0 || line[k - 1] == ' ' || line[k - 1] == '\t')) break;  // a comment to the line's end
      if (c == '"' || c == '\'') {  // a quote opens a string only where a scalar starts (it's plain text elsewhere)
        size_t p = k;
        while (p > 0 && line[p - 1] == ' ') --p;
        if (p == 0 || p <= indent || std::string_view(":-[{,").find(line[p - 1]) != std::string_view::npos) quote = c;
      }
      if (c == '[' || c == '{') {
        ++flow;
        if (static_cast<int>(indents.size()) + flow > max_depth) return TooDeep(t, line_begin + k, name, max_depth);
      }
      if ((c == ']' || c == '}') && flow > 0) --flow;
    }
  }
  if (quote != 0) return Status::Error(name + ": a quoted string is not closed (the file is cut off?)");
  if (flow != 0) return Status::Error(name + ": a [ or { is not closed (the file is cut off?)");
  return Status::Ok();
}

}  // namespace

Status CheckStorageText(std::string_view text, const std::string& name, const StorageTextLimits& limits) {
  if (text.size() > limits.max_bytes)
    return Status::Error(name + ": " + std::to_string(text.size()) + " bytes, over the limit of " +
                         std::to_string(limits.max_bytes) + " for a calibration or config");
  size_t first = 0;
  while (first < text.size() && (text[first] == ' ' || text[first] == '\t' || text[first] == '\r' || text[first] == '\n'))
    ++first;
  if (first < text.size() && text[first] == '<') return CheckXml(text, name, limits.max_depth);
  return CheckYaml(text, name, limits.max_depth);
}

}  // namespace articula::io
