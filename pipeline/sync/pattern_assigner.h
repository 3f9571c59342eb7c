// Which projector pattern each camera frame saw, decided from evidence rather
// than taken on trust: the index that GroupTracker groups by. Three sources:
//   kFrameTag   the frame's own tag (CameraFrame::pattern_index), as the
//               virtual rig provides it;
//   kTrigger    the projector's trigger events: a frame takes the pattern of
//               the one trigger whose time (+ trigger_offset_ns) lies within
//               tolerance_ns of its exposure;
//   kTimestamp  no trigger device, the projector advancing one pattern per
//               exposure: pattern = (sequence + sequence_phase) mod N, valid
//               only while sensor times advance by one frame period per
//               sequence step (checked between consecutive frames; the first
//               frame is taken as given).
// Whenever the evidence is missing, ambiguous or inconsistent the frame is
// unknown (-1), which makes GroupTracker discard the group being formed and
// wait for the next pattern 0: a wrongly indexed frame would mix two projector
// cycles in one 3D frame, a lost group only costs 25 ms.
//
// Trigger consistency. Each trigger is checked against the last accepted one
// (the first trigger is taken as given): its counter must increase, its
// pattern be (that pattern + counter delta) mod N, and its time be counter
// delta frame periods later (within twice the tolerance: the projector shows
// one pattern per camera frame), so that a corrupt counter that happens to
// agree mod N is caught too. A trigger that is not consistent is a glitch and
// frames matching it are unknown. A glitch is remembered as a candidate: a
// projector that really restarted its cycle (or a counter that was reset) is
// confirmed by the next trigger agreeing with the candidate, which
// resynchronises; a single bad report is outvoted by the next trigger
// agreeing with the last accepted one. An accepted trigger is trusted once
// the next consistent trigger follows it; if instead the chain resynchronises
// past it, it is distrusted too: its report may have masked the projector's
// fault (a stutter reported as the expected pattern shows only at the next
// trigger). An exact repeat of a held trigger (same counter, time and
// pattern) is a duplicate delivery and is ignored.
//
// Late triggers. A trigger may reach the host after its frame. Assign answers
// kWait while the frame's time window is still open, that is while no trigger
// later than the window has been seen (triggers arrive in counter order), so
// a conflicting trigger for the same window is still caught, and while its
// trigger awaits the next consistent one (usually the same trigger closes the
// window and confirms: no extra latency). The caller bounds the wait; with
// may_wait false the frame is decided with what is known: an unconfirmed
// trigger suffices if nothing arrived after it, not if only glitches did (two
// faults in a row can make one look right).
//
// No allocation, no threads: the last kTriggerHistory triggers are held in a
// fixed ring; a frame older than all of them finds no trigger.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

#include "pipeline/core/status.h"
#include "pipeline/core/trigger_event.h"

namespace articula::sync {

struct PatternAssignerOptions {
  enum class Mode { kFrameTag, kTrigger, kTimestamp };
  Mode mode = Mode::kFrameTag;
  int pattern_count = 5;                // N, patterns per projector cycle
  int64_t frame_period_ns = 5'000'000;  // 200 Hz camera
  // How far a frame's time may be from its trigger (kTrigger) or from the
  // frame grid (kTimestamp, between consecutive frames). Below half a period,
  // so that one frame can never match two consecutive triggers.
  int64_t tolerance_ns = 1'250'000;
  int64_t trigger_offset_ns = 0;  // trigger time + offset = exposure start of its frame
  int sequence_phase = 0;         // kTimestamp: pattern of sequence s is (s + phase) mod N

  bool IsValid(std::string* error) const;  // the message names the field and what was expected
};

// "frame", "trigger" or "timestamp" (config files and flags).
Expected<PatternAssignerOptions::Mode> ParsePatternSource(std::string_view name);
const char* PatternSourceName(PatternAssignerOptions::Mode mode);

struct PatternAssignerCounters {
  // Frames, each counted once when decided.
  uint64_t assigned = 0;
  uint64_t unknown = 0;              // the sum of the reasons below
  uint64_t invalid_tag = 0;          // kFrameTag: tag outside 0..N-1
  uint64_t no_trigger = 0;           // kTrigger: no trigger within tolerance
  uint64_t ambiguous_trigger = 0;    // kTrigger: two or more different triggers within tolerance
  uint64_t glitched_trigger = 0;     // kTrigger: its one trigger was a glitch or the chain resynchronised past it
  uint64_t unconfirmed_trigger = 0;  // kTrigger: only glitches followed its trigger yet, and it could not wait
  uint64_t timestamp_jumps = 0;      // kTimestamp: time delta off the frame grid
  uint64_t sequence_backwards = 0;   // kTimestamp: sequence did not increase
  uint64_t waits = 0;                // kWait answers (a frame may wait several times)
  // Triggers (kTrigger).
  uint64_t triggers = 0;            // accepted into the history, glitches included
  uint64_t duplicate_triggers = 0;  // exact repeats, ignored
  uint64_t trigger_glitches = 0;    // inconsistent with the chain (pattern, counter, time) or pattern outside 0..N-1
};

class PatternAssigner {
 public:
  static constexpr int kTriggerHistory = 64;  // 320 ms at 200 Hz

  // options must be valid (IsValid); the daemon and tools check at start-up.
  explicit PatternAssigner(const PatternAssignerOptions& options);

  // Triggers in arrival order (kTrigger; ignored by the other modes).
  void AddTrigger(const TriggerEvent& trigger);

  enum class Decision { kAssigned, kUnknown, kWait };
  // Decides the pattern of the next frame, frames in sensor order. frame_tag is
  // CameraFrame::pattern_index (used by kFrameTag only). On kAssigned *pattern
  // is 0..N-1, otherwise -1. kWait (only if may_wait): the frame's trigger, or
  // the next one confirming it, may still arrive; ask again for the same frame
  // after more triggers, or with may_wait false to decide now.
  [[nodiscard]] Decision Assign(uint64_t sequence, int64_t sensor_time_ns, int frame_tag, bool may_wait, int* pattern);

  const PatternAssignerCounters& counters() const { return counters_; }
  const PatternAssignerOptions& options() const { return options_; }

 private:
  enum class Trust {
    kPending,     // consistent with the chain, nothing seen after it
    kContested,   // pending, and glitches arrived after it
    kConfirmed,   // the next consistent trigger follows it
    kSuperseded,  // the chain resynchronised past it
    kGlitch,      // inconsistent with the chain
  };
  struct HeldTrigger {
    TriggerEvent event;
    int64_t exposure_ns = 0;  // event.time_ns + trigger_offset_ns
    Trust trust = Trust::kGlitch;
  };
  struct ChainLink {  // a trigger the next one is checked against
    bool valid = false;
    uint64_t sequence = 0;
    int64_t time_ns = 0;
    int pattern_index = 0;
  };

  Decision AssignFromTrigger(int64_t sensor_time_ns, bool may_wait, int* pattern);
  Decision AssignFromTimestamp(uint64_t sequence, int64_t sensor_time_ns, int* pattern);
  bool Follows(const ChainLink& link, const TriggerEvent& trigger) const;
  void Accept(const TriggerEvent& trigger, Trust previous_becomes);
  HeldTrigger* HeldAccepted();  // the last accepted trigger in the ring, if still held
  // to - from is steps frame periods, within tolerance_ns.
  bool OnGrid(int64_t from_ns, int64_t to_ns, uint64_t steps, int64_t tolerance_ns) const;
  Decision Assigned(int value, int* pattern);
  Decision Unknown(uint64_t* reason, int* pattern);

  PatternAssignerOptions options_;
  PatternAssignerCounters counters_;

  std::array<HeldTrigger, kTriggerHistory> history_{};
  int history_size_ = 0;
  int history_next_ = 0;  // ring slot the next trigger goes to
  bool any_trigger_ = false;
  int64_t latest_exposure_ns_ = 0;  // latest trigger exposure time seen
  ChainLink accepted_;              // last trigger consistent with the chain
  int accepted_slot_ = -1;          // its ring slot
  ChainLink candidate_;             // last glitch, confirmed if the next trigger follows it

  bool have_last_frame_ = false;  // kTimestamp
  uint64_t last_sequence_ = 0;
  int64_t last_time_ns_ = 0;
};

}  // namespace articula::sync
