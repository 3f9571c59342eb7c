// LivenessWatch: three time points and the last sample. See liveness.h.
#include "daemon/liveness.h"

#include <algorithm>
#include <cstdio>

namespace articula::daemon {
namespace {

// "1.3 s": a duration for a log line, to a tenth of a second.
std::string Seconds(LivenessWatch::Clock::duration d) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.1f s", std::chrono::duration<double>(d).count());
  return text;
}

}  // namespace

LivenessWatch::LivenessWatch(std::chrono::milliseconds stall_timeout) : stall_timeout_(stall_timeout) {}

void LivenessWatch::Update(const LivenessSample& sample, Clock::time_point now) {
  if (!started_ || !sample.source_expected) {
    // First reading, or an idle source: the clocks (re)start here.
    started_ = true;
    last_frame_ = last_3d_ = arriving_since_ = now;
    last_ = sample;
    return;
  }
  if (sample.frames != last_.frames) {
    if (now - last_frame_ > stall_timeout_) arriving_since_ = now;  // frames resume after a stall
    last_frame_ = now;
  }
  if (sample.frames_3d != last_.frames_3d) last_3d_ = now;
  last_ = sample;
}

bool LivenessWatch::Healthy(Clock::time_point now) {
  reason_.clear();
  if (!started_) {
    reason_ = "no pipeline progress reported yet";
    return false;
  }
  if (!last_.source_expected) return true;
  const Clock::duration no_frame = now - last_frame_;
  if (no_frame > stall_timeout_) {
    reason_ = "no camera frame for " + Seconds(no_frame);
    return false;
  }
  const Clock::duration no_output = now - std::max(last_3d_, arriving_since_);
  if (no_output > stall_timeout_) {
    reason_ = "frames arriving but no 3D frame out for " + Seconds(no_output);
    return false;
  }
  return true;
}

}  // namespace articula::daemon
