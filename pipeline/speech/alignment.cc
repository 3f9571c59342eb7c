#include "pipeline/speech/alignment.h"

#include <algorithm>

namespace articula::speech {

const AlignedPhone* Alignment::PhoneAt(double t_s) const {
  if (phones.empty()) return nullptr;
  auto it = std::upper_bound(phones.begin(), phones.end(), t_s,
                             [](double t, const AlignedPhone& p) { return t < p.end_s; });
  if (it == phones.end()) --it;
  return &*it;
}

}  // namespace articula::speech
