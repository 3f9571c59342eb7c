// One projector trigger: the projector showed pattern `pattern_index` at
// `time_ns` (camera clock), its `sequence`-th pattern since it started.
// Trigger devices report these; sessions record them (/projector/trigger).
#pragma once

#include <cstdint>

namespace articula {

struct TriggerEvent {
  uint64_t sequence = 0;  // trigger counter, +1 per pattern shown
  int64_t time_ns = 0;    // camera clock
  int pattern_index = 0;
};

}  // namespace articula
