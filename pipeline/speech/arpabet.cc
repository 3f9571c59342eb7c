#include "pipeline/speech/arpabet.h"

#include <algorithm>
#include <cctype>

namespace articula::speech {

bool IsArpabetPhone(std::string_view phone) {
  return std::any_of(kArpabetPhones.begin(), kArpabetPhones.end(), [&](const char* p) { return phone == p; });
}

std::string NormalizeArpabet(std::string_view phone) {
  std::string p;
  for (char c : phone) p += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  if (!p.empty() && p.back() >= '0' && p.back() <= '2') p.pop_back();
  return IsArpabetPhone(p) ? p : std::string();
}

std::string FestivalToArpabet(std::string_view phone) {
  static constexpr std::pair<std::string_view, std::string_view> kOdd[] = {
      {"pau", "SIL"}, {"h#", "SIL"}, {"brth", "SIL"}, {"ax", "AH"}, {"axr", "ER"}, {"ix", "IH"},
      {"dx", "T"},    {"el", "L"},   {"em", "M"},     {"en", "N"},  {"nx", "N"},   {"hv", "HH"}};
  for (const auto& [festival, arpabet] : kOdd)
    if (phone == festival) return std::string(arpabet);
  return NormalizeArpabet(phone);
}

}  // namespace articula::speech
