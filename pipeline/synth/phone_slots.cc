#include "pipeline/synth/phone_slots.h"

#include <cmath>

namespace articula::synth {

std::vector<PhoneSlot> SlotsOf(const speech::Alignment& alignment, double slot_s) {
  std::vector<PhoneSlot> out;
  if (alignment.phones.empty() || !(slot_s > 0)) return out;
  const size_t n = static_cast<size_t>(std::ceil(alignment.duration_s / slot_s - 1e-9));
  out.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    const speech::AlignedPhone* p = alignment.PhoneAt((static_cast<double>(i) + 0.5) * slot_s);
    PhoneSlot s;
    s.phone_index = static_cast<int>(p - alignment.phones.data());
    s.phone = p->phone;
    out.push_back(s);
  }
  // Each run of one phone index: the slots' places in it.
  for (size_t i = 0; i < out.size();) {
    size_t j = i;
    while (j < out.size() && out[j].phone_index == out[i].phone_index) ++j;
    for (size_t k = i; k < j; ++k) {
      out[k].slot_in_phone = static_cast<int>(k - i);
      out[k].phone_slots = static_cast<int>(j - i);
    }
    i = j;
  }
  return out;
}

}  // namespace articula::synth
