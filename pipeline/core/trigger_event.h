// A projector trigger: the projector reports each pattern it shows with its
// trigger counter and the time of the trigger on the camera clock. Recorded in
// sessions (/projector/trigger) and, live, the evidence from which the sync
// stage decides which pattern each camera frame saw (sync::PatternAssigner).
#pragma once

#include <cstdint>

namespace articula {

struct TriggerEvent {
  uint64_t sequence = 0;  // trigger counter, +1 per pattern shown
  int64_t time_ns = 0;    // camera clock
  int pattern_index = 0;  // the pattern shown, 0..N-1 within its cycle
};

}  // namespace articula
