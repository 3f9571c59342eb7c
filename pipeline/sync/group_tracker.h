// The decision behind forming pattern groups, on frame identities alone
// (sensor sequence number, pattern index): whether a frame extends the group
// being formed, starts a new one, completes it, or is dropped, and how many
// frames of a broken group are discarded. A group is pattern_count frames
// with pattern indices 0..N-1 and consecutive sequence numbers; a dropped
// frame, a desynchronised pattern index or a start in the middle of a cycle
// breaks the group, which is discarded whole, and grouping resumes at the
// next frame of pattern 0. GroupAssembler (offline, copying frames) and the
// daemon's sync stage (frames in pool slots) share it.
#pragma once

#include <cstdint>

namespace articula::sync {

struct GroupStats {
  uint64_t frames_in = 0;
  uint64_t groups = 0;            // complete groups delivered
  uint64_t groups_dropped = 0;    // partial groups discarded
  uint64_t frames_dropped = 0;    // frames not delivered in a group
  uint64_t sequence_gaps = 0;     // frames missing according to sequence numbers
};

class GroupTracker {
 public:
  explicit GroupTracker(int pattern_count) : pattern_count_(pattern_count) {}

  enum class Step {
    kDropped,    // the frame belongs to no group (not pattern 0 and not continuing one)
    kExtended,   // the frame joined the group being formed (kStarted: as its first)
    kStarted,
    kCompleted,  // the frame completed the group: deliver it
  };
  struct Result {
    Step step = Step::kDropped;
    int discarded = 0;  // frames of the group being formed, discarded before this frame
  };
  Result Push(uint64_t sequence, int pattern_index);
  // Ends the stream: the frames of a partial group, now discarded.
  int Finish();
  // Frames of the group being formed.
  int partial() const { return partial_; }
  const GroupStats& stats() const { return stats_; }

 private:
  int Discard();
  int pattern_count_;
  int partial_ = 0;
  bool have_last_ = false;
  uint64_t last_sequence_ = 0;
  GroupStats stats_;
};

}  // namespace articula::sync
