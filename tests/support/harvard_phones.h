// Festival's phone timeline (festvox kal_diphone) for Harvard sentence 1,
// "The birch canoe slid on the smooth planks.": the speech the virtual-rig
// tests give the head (the mouth opens wide on "aa" at 1.24 s and "ae" at
// 2.0 s).
#pragma once

#include <utility>
#include <vector>

#include "pipeline/speech/phone_timeline.h"

namespace articula::testing {

inline std::vector<speech::Phone> HarvardOnePhones() {
  const std::pair<const char*, double> ends[] = {
      {"pau", 0.220}, {"dh", 0.257}, {"ax", 0.301}, {"b", 0.411},  {"er", 0.505}, {"ch", 0.606}, {"k", 0.706},
      {"ax", 0.736},  {"n", 0.799},  {"uw", 0.923}, {"s", 1.033},  {"l", 1.084},  {"ih", 1.152}, {"d", 1.186},
      {"aa", 1.286},  {"n", 1.347},  {"dh", 1.368}, {"ax", 1.438}, {"s", 1.547},  {"m", 1.600},  {"uw", 1.712},
      {"dh", 1.741},  {"p", 1.856},  {"l", 1.923},  {"ae", 2.135}, {"ng", 2.219}, {"k", 2.354},  {"s", 2.561},
      {"pau", 3.009}};
  std::vector<speech::Phone> phones;
  double t = 0;
  for (const auto& [name, end] : ends) {
    phones.push_back({name, t, end});
    t = end;
  }
  return phones;
}

}  // namespace articula::testing
