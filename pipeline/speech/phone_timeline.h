// Phone timelines: which phone is spoken when. Festival's segment files
// (utt.save.segs) give each phone's end time; phone names are Festival's
// radio set (pau, dh, ax, ...), which maps onto ARPAbet (pau = silence).
#pragma once

#include <string>
#include <vector>

#include "pipeline/core/status.h"

namespace articula::speech {

struct Phone {
  std::string name;
  double start_s = 0, end_s = 0;
  double centre_s() const { return 0.5 * (start_s + end_s); }
};

// Parses a Festival segment file: a header ending in a line "#", then lines
// "END_TIME COLOUR PHONE". `name` names the source in errors.
Expected<std::vector<Phone>> ParseFestivalSegs(const std::string& text, const std::string& name);

}  // namespace articula::speech
