#include "pipeline/sync/group_tracker.h"

namespace articula::sync {

int GroupTracker::Discard() {
  const int n = partial_;
  if (n > 0) {
    ++stats_.groups_dropped;
    stats_.frames_dropped += static_cast<uint64_t>(n);
  }
  partial_ = 0;
  return n;
}

GroupTracker::Result GroupTracker::Push(uint64_t sequence, int pattern_index) {
  ++stats_.frames_in;
  if (have_last_ && sequence > last_sequence_ + 1) stats_.sequence_gaps += sequence - last_sequence_ - 1;
  const bool continues = partial_ > 0 && sequence == last_sequence_ + 1 && pattern_index == partial_;
  have_last_ = true;
  last_sequence_ = sequence;
  Result r;
  if (!continues) {
    r.discarded = Discard();
    if (pattern_index != 0) {
      ++stats_.frames_dropped;
      r.step = Step::kDropped;
      return r;
    }
  }
  ++partial_;
  if (partial_ < pattern_count_) {
    r.step = partial_ == 1 ? Step::kStarted : Step::kExtended;
    return r;
  }
  ++stats_.groups;
  partial_ = 0;
  r.step = Step::kCompleted;
  return r;
}

int GroupTracker::Finish() { return Discard(); }

}  // namespace articula::sync
