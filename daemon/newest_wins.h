// Rate adaptation for a stage slower than its input: take the newest item
// waiting on the ring and hand each older one to `stale` (to be freed and
// counted), so latency stays bounded and nothing queues without limit.
#pragma once

#include "daemon/spsc_ring.h"

namespace articula::daemon {

// False when nothing was waiting. `stale(item)` for each item skipped.
template <typename T, typename Stale>
bool TakeNewest(SpscRing<T>* ring, T* out, Stale&& stale) {
  if (!ring->TryPop(out)) return false;
  T newer;
  while (ring->TryPop(&newer)) {
    stale(*out);
    *out = newer;
  }
  return true;
}

}  // namespace articula::daemon
