// The daemon's one clock for host times: CLOCK_MONOTONIC in nanoseconds
// (steady_clock on Linux), the clock frames are stamped on at arrival and
// latencies are measured on.
#pragma once

#include <chrono>
#include <cstdint>

namespace articula::daemon {

inline int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace articula::daemon
