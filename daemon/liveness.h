// Whether the pipeline is alive, judged from its progress rather than from a
// thread that merely runs: the systemd watchdog is pinged only while this says
// so, so a camera that stops delivering or a pipeline that stops producing 3D
// frames gets the daemon restarted, while a daemon whose main loop still spins
// does not hide the hang.
//
// The main thread feeds it, every 20-100 ms, the pipeline's counters (camera
// frames read, 3D frames out; DataflowStatus::frames and ::out) and whether
// the source is currently expected to deliver, with the time. Healthy(now):
//   - a source not expected to deliver (a replay that ended and is idle) is
//     alive whatever the counters do;
//   - otherwise camera frames must have advanced within stall_timeout, and,
//     while frames arrive, 3D frames too: within stall_timeout of the last 3D
//     frame or of the moment frames started arriving, whichever is later.
// The clocks start at the first sample and restart when the source becomes
// expected again, so start-up and resuming get a full stall_timeout. A counter
// that changes in either direction counts as progress (a reload that rebuilds
// the pipeline starts it from 0 again).
//
// Plain and single-threaded: no clock of its own, no locks; tests pass
// synthetic times.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace articula::daemon {

// One reading of the pipeline's progress.
struct LivenessSample {
  uint64_t frames = 0;          // camera frames read so far
  uint64_t frames_3d = 0;       // 3D frames out so far
  bool source_expected = true;  // whether the source is meant to deliver now
};

class LivenessWatch {
 public:
  using Clock = std::chrono::steady_clock;

  explicit LivenessWatch(std::chrono::milliseconds stall_timeout = std::chrono::seconds(1));

  // Records a reading taken at `now` (times never go back).
  void Update(const LivenessSample& sample, Clock::time_point now);

  // Whether the pipeline is alive at `now` (see above); when not, reason()
  // says what stalled and for how long. False before the first Update().
  bool Healthy(Clock::time_point now);

  // Why the last Healthy() call said false, e.g. "no camera frame for 1.3 s" or
  // "frames arriving but no 3D frame out for 2.0 s"; empty after true.
  const std::string& reason() const { return reason_; }

  std::chrono::milliseconds stall_timeout() const { return stall_timeout_; }

 private:
  std::chrono::milliseconds stall_timeout_;
  bool started_ = false;
  LivenessSample last_;
  Clock::time_point last_frame_{};      // frames last changed (or the clocks restarted)
  Clock::time_point last_3d_{};         // 3D frames last changed (or the clocks restarted)
  Clock::time_point arriving_since_{};  // frames have been arriving without a stall since
  std::string reason_;
};

}  // namespace articula::daemon
