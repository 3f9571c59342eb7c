// An alignment as the synthesis sees it: one phone per 10 ms slot (the
// aligner's own resolution), with where the slot lies inside its phone.
#pragma once

#include <string>
#include <vector>

#include "pipeline/speech/alignment.h"

namespace articula::synth {

struct PhoneSlot {
  int phone_index = -1;  // into Alignment::phones
  std::string phone;     // ARPAbet or SIL
  int slot_in_phone = 0, phone_slots = 1;  // this slot's place in its phone, and the phone's length in slots
};

// Slots of `slot_s` covering [0, alignment.duration_s); slot i is the phone
// at its middle, (i + 0.5) slot_s.
std::vector<PhoneSlot> SlotsOf(const speech::Alignment& alignment, double slot_s = 0.01);

}  // namespace articula::synth
