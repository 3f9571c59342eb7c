// PatternAssigner driven together with GroupTracker, as the daemon's sync
// stage drives them, over synthetic 200 Hz streams (N = 5) built with their
// truth: for every exposure slot, the pattern the projector really showed and
// the projector cycle it belonged to. Faults are injected into the evidence
// (frames, triggers, timestamps); the counts asserted are frames and groups.
// Every test also asserts the one property that matters most: no completed
// group holds anything but patterns 0..4 of one projector cycle.
#include "pipeline/sync/pattern_assigner.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "pipeline/sync/group_tracker.h"

namespace articula::sync {
namespace {

using Mode = PatternAssignerOptions::Mode;
using Decision = PatternAssigner::Decision;

constexpr int kN = 5;
constexpr int64_t kPeriod = 5'000'000;       // 200 Hz
constexpr int64_t kTolerance = kPeriod / 4;  // the default, 1.25 ms
constexpr int64_t kT0 = 3'000'000'000;       // camera clock at slot 0
constexpr int64_t kReadout = 2'000'000;      // a frame reaches the host 2 ms after its exposure starts
constexpr uint64_t kFirstSequence = 1000;    // camera frame counter at slot 0
constexpr uint64_t kFirstCounter = 70000;    // projector trigger counter at slot 0

// What the projector really showed during one exposure slot. pattern -1: not
// known (the exposure straddled a timing fault, or the projector's reports
// about it are inconsistent); no group may contain it.
struct Truth {
  int pattern = 0;
  int64_t cycle = 0;
};

struct Frame {
  uint64_t sequence = 0;
  int64_t time_ns = 0;
  int tag = -1;
  int slot = 0;
  int64_t arrival_ns = 0;
};

struct Trigger {
  TriggerEvent event;
  int64_t arrival_ns = 0;
};

struct Stream {
  std::vector<Truth> truth;       // per slot
  std::vector<Frame> frames;      // in sensor order
  std::vector<Trigger> triggers;  // in arrival order
};

struct StreamSpec {
  int slots = 1000;
  int first_pattern = 0;
  bool tag_frames = false;         // frame tag = truth (the virtual rig), else -1 (must not be used)
  int64_t trigger_latency_ns = 0;  // delivery of a trigger after its time
};

// A fault-free stream: one frame and one trigger per slot.
Stream CleanStream(const StreamSpec& spec) {
  Stream s;
  for (int slot = 0; slot < spec.slots; ++slot) {
    const int k = slot + spec.first_pattern;
    s.truth.push_back({k % kN, k / kN});
    const int64_t t = kT0 + slot * kPeriod;
    s.frames.push_back({kFirstSequence + slot, t, spec.tag_frames ? k % kN : -1, slot, t + kReadout});
    s.triggers.push_back({{kFirstCounter + slot, t, k % kN}, t + spec.trigger_latency_ns});
  }
  return s;
}

Frame* FrameOfSlot(Stream* s, int slot) {
  for (Frame& f : s->frames)
    if (f.slot == slot) return &f;
  return nullptr;
}

void RemoveFrame(Stream* s, int slot) {
  std::erase_if(s->frames, [slot](const Frame& f) { return f.slot == slot; });
}

// Inserts a trigger delivered right after the trigger at index `after`.
void InsertTriggerAfter(Stream* s, int after, const TriggerEvent& event) {
  const Trigger t{event, s->triggers[after].arrival_ns};
  s->triggers.insert(s->triggers.begin() + after + 1, t);
}

PatternAssignerOptions Options(Mode mode, int first_pattern = 0) {
  PatternAssignerOptions o;
  o.mode = mode;
  o.pattern_count = kN;
  // kTimestamp: pattern of sequence s is (s + phase) mod N; slot 0 (sequence
  // kFirstSequence) shows first_pattern.
  o.sequence_phase = static_cast<int>(((first_pattern - static_cast<int64_t>(kFirstSequence % kN)) % kN + kN) % kN);
  return o;
}

struct DriveResult {
  uint64_t mixed_groups = 0;   // completed groups that are not patterns 0..4 of one projector cycle
  std::set<int> group_starts;  // slot of each completed group's first frame
  GroupStats tracker;
  PatternAssignerCounters assigner;
};

// The daemon's loop: triggers and frames merged in arrival order; a frame is
// decided as soon as the assigner will, waiting while fewer than
// max_wait_frames newer frames are queued behind it and the stream goes on.
DriveResult Drive(const PatternAssignerOptions& options, const Stream& s, int max_wait_frames = 4) {
  PatternAssigner assigner(options);
  GroupTracker tracker(options.pattern_count);
  DriveResult result;
  std::deque<Frame> queue;
  std::vector<int> group;  // slots of the group being formed

  auto decide = [&](bool ended) {
    while (!queue.empty()) {
      const Frame& f = queue.front();
      const bool may_wait = !ended && static_cast<int>(queue.size()) - 1 < max_wait_frames;
      int pattern = -2;
      const Decision d = assigner.Assign(f.sequence, f.time_ns, f.tag, may_wait, &pattern);
      if (d == Decision::kWait) {
        EXPECT_TRUE(may_wait);
        return;
      }
      EXPECT_EQ(d == Decision::kAssigned, pattern >= 0 && pattern < kN);
      const GroupTracker::Result r = tracker.Push(f.sequence, pattern);
      if (r.discarded > 0 || r.step == GroupTracker::Step::kDropped || r.step == GroupTracker::Step::kStarted) {
        group.clear();
      }
      if (r.step != GroupTracker::Step::kDropped) group.push_back(f.slot);
      if (r.step == GroupTracker::Step::kCompleted) {
        bool one_cycle = static_cast<int>(group.size()) == options.pattern_count;
        for (size_t j = 0; one_cycle && j < group.size(); ++j) {
          const Truth& t = s.truth[group[j]];
          one_cycle = t.pattern == static_cast<int>(j) && t.cycle == s.truth[group[0]].cycle;
        }
        if (!one_cycle) ++result.mixed_groups;
        result.group_starts.insert(group[0]);
        group.clear();
      }
      queue.pop_front();
    }
  };

  size_t fi = 0, ti = 0;
  while (fi < s.frames.size() || ti < s.triggers.size()) {
    if (ti < s.triggers.size() && (fi == s.frames.size() || s.triggers[ti].arrival_ns <= s.frames[fi].arrival_ns)) {
      assigner.AddTrigger(s.triggers[ti++].event);
    } else {
      queue.push_back(s.frames[fi++]);
    }
    decide(false);
  }
  decide(true);
  tracker.Finish();
  result.tracker = tracker.stats();
  result.assigner = assigner.counters();
  return result;
}

// First slots of the projector's complete cycles (by truth) that no
// completed group delivered.
std::vector<int> LostCycles(const Stream& s, const DriveResult& r) {
  std::vector<int> lost;
  for (int a = 0; a + kN <= static_cast<int>(s.truth.size()); ++a) {
    bool cycle = true;
    for (int j = 0; cycle && j < kN; ++j)
      cycle = s.truth[a + j].pattern == j && s.truth[a + j].cycle == s.truth[a].cycle;
    if (cycle && !r.group_starts.count(a)) lost.push_back(a);
  }
  return lost;
}

// For a stream whose cycles start at every multiple of N: the cycle starts
// no completed group delivered (truth aside: for streams where a fault makes
// the truth of a slot unknown).
std::vector<int> MissingGroups(const DriveResult& r, int slots) {
  std::vector<int> missing;
  for (int a = 0; a + kN <= slots; a += kN)
    if (!r.group_starts.count(a)) missing.push_back(a);
  return missing;
}

constexpr Mode kAllModes[] = {Mode::kFrameTag, Mode::kTrigger, Mode::kTimestamp};

// ---------------------------------------------------------------- clean runs

TEST(PatternAssigner, CleanStreamCompletesEveryGroupInEveryMode) {
  for (Mode mode : kAllModes) {
    SCOPED_TRACE(PatternSourceName(mode));
    const Stream s = CleanStream({.slots = 1000, .tag_frames = mode == Mode::kFrameTag});
    const DriveResult r = Drive(Options(mode), s);
    EXPECT_EQ(r.tracker.groups, 1000u / kN);
    EXPECT_EQ(r.tracker.frames_dropped, 0u);
    EXPECT_EQ(r.assigner.assigned, 1000u);
    EXPECT_EQ(r.assigner.unknown, 0u);
    EXPECT_EQ(r.mixed_groups, 0u);
  }
}

// The first frame shows pattern 3: frames 0 and 1 (patterns 3, 4) are
// dropped, every cycle from slot 2 on is complete.
TEST(PatternAssigner, AStartMidCycleDropsTwoFramesThenCompletesAll) {
  for (Mode mode : kAllModes) {
    SCOPED_TRACE(PatternSourceName(mode));
    const Stream s = CleanStream({.slots = 1002, .first_pattern = 3, .tag_frames = mode == Mode::kFrameTag});
    const DriveResult r = Drive(Options(mode, 3), s);
    EXPECT_EQ(r.tracker.frames_dropped, 2u);
    EXPECT_EQ(r.tracker.groups_dropped, 0u);
    EXPECT_EQ(r.tracker.groups, 1000u / kN);
    EXPECT_EQ(*r.group_starts.begin(), 2);
    EXPECT_EQ(r.mixed_groups, 0u);
  }
}

// ------------------------------------------------------------- camera faults

// Slot 52 (pattern 2 of the cycle at 50) never reaches the host: that group
// alone is lost, its 4 other frames dropped.
TEST(PatternAssigner, ADroppedCameraFrameLosesExactlyItsGroup) {
  for (Mode mode : kAllModes) {
    SCOPED_TRACE(PatternSourceName(mode));
    Stream s = CleanStream({.slots = 1000, .tag_frames = mode == Mode::kFrameTag});
    RemoveFrame(&s, 52);
    const DriveResult r = Drive(Options(mode), s);
    EXPECT_EQ(LostCycles(s, r), std::vector<int>{50});
    EXPECT_EQ(r.tracker.groups, 199u);
    EXPECT_EQ(r.tracker.frames_dropped, 4u);
    EXPECT_EQ(r.assigner.unknown, 0u);
    EXPECT_EQ(r.mixed_groups, 0u);
  }
}

// ------------------------------------------------------------ trigger faults

// The same trigger delivered twice, once at once and once three triggers
// later: both repeats ignored, nothing lost.
TEST(PatternAssigner, DuplicatedTriggersLoseNothing) {
  Stream s = CleanStream({.slots = 1000});
  const TriggerEvent t52 = s.triggers[52].event, t70 = s.triggers[70].event;
  InsertTriggerAfter(&s, 73, t70);
  InsertTriggerAfter(&s, 52, t52);
  const DriveResult r = Drive(Options(Mode::kTrigger), s);
  EXPECT_EQ(r.assigner.duplicate_triggers, 2u);
  EXPECT_EQ(r.assigner.trigger_glitches, 0u);
  EXPECT_EQ(r.assigner.unknown, 0u);
  EXPECT_EQ(r.tracker.groups, 200u);
  EXPECT_TRUE(LostCycles(s, r).empty());
  EXPECT_EQ(r.mixed_groups, 0u);
}

// A second trigger for the time of slot 52 (or 54, the last of its cycle)
// with another pattern, with the same or another counter, delivered before or
// after the true one. Which pattern the exposure saw is unknown (truth -1):
// the frame is ambiguous and its group alone is lost (the next cycle is
// whole: the spurious trigger does not break the chain).
TEST(PatternAssigner, AConflictingTriggerLosesItsGroupOnly) {
  for (int slot : {52, 54}) {
    for (uint64_t counter_shift : {0u, 1000u}) {
      for (bool before : {false, true}) {
        SCOPED_TRACE(testing::Message() << "slot " << slot << " counter +" << counter_shift
                                        << (before ? " before" : " after"));
        Stream s = CleanStream({.slots = 1000});
        TriggerEvent spurious = s.triggers[slot].event;
        spurious.sequence += counter_shift;
        spurious.pattern_index = (spurious.pattern_index + 2) % kN;
        spurious.time_ns += 200'000;
        InsertTriggerAfter(&s, before ? slot - 1 : slot, spurious);
        s.truth[slot].pattern = -1;
        const DriveResult r = Drive(Options(Mode::kTrigger), s);
        EXPECT_EQ(r.assigner.ambiguous_trigger, 1u);
        EXPECT_EQ(r.assigner.unknown, 1u);
        EXPECT_EQ(r.assigner.trigger_glitches, 1u);
        EXPECT_EQ(MissingGroups(r, 1000), std::vector<int>{50});
        EXPECT_EQ(r.tracker.groups, 199u);
        EXPECT_EQ(r.mixed_groups, 0u);
      }
    }
  }
}

// Slot 52's trigger reports a time 1.5 ms early or late (beyond the 1.25 ms
// tolerance): frame 52 has no trigger. 4 ms late it also lands within
// tolerance of frame 53, which becomes ambiguous, and is a glitch (4 ms off
// the trigger grid: more than twice the tolerance). Either way only the cycle
// at 50 is lost.
TEST(PatternAssigner, ATriggerOffByMoreThanToleranceLosesItsGroup) {
  for (int64_t error_ns : {1'500'000, -1'500'000, 4'000'000}) {
    SCOPED_TRACE(testing::Message() << "error " << error_ns << " ns");
    Stream s = CleanStream({.slots = 1000});
    s.triggers[52].event.time_ns += error_ns;
    const DriveResult r = Drive(Options(Mode::kTrigger), s);
    EXPECT_EQ(r.assigner.no_trigger, 1u);
    EXPECT_EQ(r.assigner.ambiguous_trigger, error_ns == 4'000'000 ? 1u : 0u);
    EXPECT_EQ(r.assigner.trigger_glitches, error_ns == 4'000'000 ? 1u : 0u);
    EXPECT_EQ(LostCycles(s, r), std::vector<int>{50});
    EXPECT_EQ(r.mixed_groups, 0u);
  }
}

// Just within tolerance (1.2 ms) the trigger still matches: nothing lost.
TEST(PatternAssigner, ATriggerWithinToleranceStillMatches) {
  Stream s = CleanStream({.slots = 1000});
  s.triggers[52].event.time_ns += 1'200'000;
  s.triggers[53].event.time_ns -= 1'200'000;
  const DriveResult r = Drive(Options(Mode::kTrigger), s);
  EXPECT_EQ(r.assigner.unknown, 0u);
  EXPECT_EQ(r.tracker.groups, 200u);
}

// A fixed cable/processing delay between trigger and exposure is removed by
// trigger_offset_ns.
TEST(PatternAssigner, TriggerOffsetAlignsTriggersWithExposures) {
  Stream s = CleanStream({.slots = 1000});
  for (Trigger& t : s.triggers) t.event.time_ns -= 2'000'000;  // triggers timestamped 2 ms before exposure
  PatternAssignerOptions o = Options(Mode::kTrigger);
  EXPECT_EQ(Drive(o, s).tracker.groups, 0u);  // 2 ms off: no frame matches
  o.trigger_offset_ns = 2'000'000;
  const DriveResult r = Drive(o, s);
  EXPECT_EQ(r.tracker.groups, 200u);
  EXPECT_EQ(r.mixed_groups, 0u);
}

// The trigger reaches the host after its frame. The frame waits while its
// window is open (no later trigger seen, a conflicting one could still come)
// and is assigned once the next trigger closes the window and confirms its
// trigger. A caller that can wait no more gets the pattern of an unconfirmed
// trigger if nothing came after it, unknown if only a glitch did.
TEST(PatternAssigner, AFrameWaitsForItsLateTrigger) {
  PatternAssigner a(Options(Mode::kTrigger));
  int pattern = 0;
  auto time = [](int k) { return kT0 + k * kPeriod; };
  auto trigger = [&](int k, int pattern_index) { a.AddTrigger({kFirstCounter + k, time(k), pattern_index}); };
  EXPECT_EQ(a.Assign(10, time(10), -1, true, &pattern), Decision::kWait);  // nothing seen yet
  EXPECT_EQ(pattern, -1);
  for (int k = 0; k < 10; ++k) trigger(k, k % kN);
  EXPECT_EQ(a.Assign(10, time(10), -1, true, &pattern), Decision::kWait);
  trigger(10, 0);
  EXPECT_EQ(a.Assign(10, time(10), -1, true, &pattern), Decision::kWait);  // window still open
  trigger(11, 1);
  EXPECT_EQ(a.Assign(10, time(10), -1, true, &pattern), Decision::kAssigned);  // trigger 11 also confirms trigger 10
  EXPECT_EQ(pattern, 0);
  // Frame 11: its trigger is in, nothing after it; the caller can wait no
  // more: nothing contradicts it.
  EXPECT_EQ(a.Assign(11, time(11), -1, false, &pattern), Decision::kAssigned);
  EXPECT_EQ(pattern, 1);
  // Frame 12: its trigger is followed by a glitch only (pattern 0 after 2).
  trigger(12, 2);
  trigger(13, 0);
  EXPECT_EQ(a.Assign(12, time(12), -1, true, &pattern), Decision::kWait);  // the next good trigger may still come
  EXPECT_EQ(a.Assign(12, time(12), -1, false, &pattern), Decision::kUnknown);
  EXPECT_EQ(a.Assign(13, time(13), -1, false, &pattern), Decision::kUnknown);  // the glitch itself
  EXPECT_EQ(a.Assign(14, time(14), -1, false, &pattern), Decision::kUnknown);  // no trigger
  EXPECT_EQ(pattern, -1);
  EXPECT_EQ(a.counters().assigned, 2u);
  EXPECT_EQ(a.counters().unknown, 3u);
  EXPECT_EQ(a.counters().unconfirmed_trigger, 1u);
  EXPECT_EQ(a.counters().glitched_trigger, 1u);
  EXPECT_EQ(a.counters().no_trigger, 1u);
  EXPECT_EQ(a.counters().waits, 4u);
}

// Every trigger arrives 10 ms (two frames) after its exposure. Waiting up to
// 4 frames loses nothing; waiting only 1 frame decides each frame before its
// trigger is in, loses every group, and still mixes none.
TEST(PatternAssigner, TriggersTwoFramesLateAreWaitedFor) {
  const Stream s = CleanStream({.slots = 1000, .trigger_latency_ns = 2 * kPeriod});
  const DriveResult r = Drive(Options(Mode::kTrigger), s, 4);
  EXPECT_EQ(r.tracker.groups, 200u);
  EXPECT_EQ(r.assigner.unknown, 0u);
  EXPECT_GE(r.assigner.waits, 1000u);
  const DriveResult hasty = Drive(Options(Mode::kTrigger), s, 1);
  EXPECT_EQ(hasty.tracker.groups, 0u);
  EXPECT_EQ(hasty.assigner.no_trigger, 999u);  // the last frame is decided at the end, all triggers in
  EXPECT_EQ(hasty.mixed_groups, 0u);
}

// The projector restarts its cycle at slot 52 (shows pattern 0 where 2 was
// due) and reports it truthfully. The trigger does not follow the chain: a
// glitch. The broken cycle at 50 is lost, and so is the cycle the restart
// began (52..56, although whole): a glitched cycle never yields a group. The
// next trigger confirms the new phase; groups resume at 57. The chain having
// resynchronised past slot 51, that trigger is distrusted too (unknown
// frames: 51, 52).
TEST(PatternAssigner, AProjectorRestartNeverYieldsAGroupFromTheGlitchedCycle) {
  Stream s = CleanStream({.slots = 1002});  // the new phase ends on a whole cycle
  for (int slot = 52; slot < static_cast<int>(s.truth.size()); ++slot) {
    const int k = slot - 52;
    s.truth[slot] = {k % kN, 1000 + k / kN};
    s.triggers[slot].event.pattern_index = k % kN;
  }
  const DriveResult r = Drive(Options(Mode::kTrigger), s);
  EXPECT_EQ(r.assigner.trigger_glitches, 1u);
  EXPECT_EQ(r.assigner.glitched_trigger, 2u);
  EXPECT_EQ(LostCycles(s, r), std::vector<int>{52});
  EXPECT_EQ(*r.group_starts.upper_bound(45), 57);
  EXPECT_EQ(r.tracker.frames_dropped, 2u + 5u);  // 50, 51 of the broken cycle; 52..56
  EXPECT_EQ(r.mixed_groups, 0u);
}

// One bad report: a trigger with a wrong pattern (or outside 0..N-1), or with
// a counter that does not increase or jumps (by a multiple of N too: the
// pattern then agrees, the trigger time does not). What the projector showed then
// is unknown (truth -1) and so is the frame; the next trigger follows the
// last good one, so only that cycle is lost, even when the bad report is the
// last pattern of its cycle.
TEST(PatternAssigner, ASingleBadTriggerReportLosesOnlyItsGroup) {
  struct Case {
    const char* what;
    int slot;
    int pattern_shift;
    int pattern;  // if >= 0 or == -1 replaces the pattern, else unchanged
    int64_t counter_shift;
  };
  const Case cases[] = {
      {"wrong pattern", 52, 1, -2, 0},
      {"wrong pattern, last of cycle", 54, 2, -2, 0},
      {"pattern out of range", 52, 0, 7, 0},
      {"negative pattern", 54, 0, -1, 0},
      {"counter backwards", 52, 0, -2, -3},
      {"counter repeated", 54, 0, -2, -1},
      {"counter far ahead", 53, 0, -2, 1'000'001},
      {"counter ahead by N", 53, 0, -2, kN},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    Stream s = CleanStream({.slots = 1000});
    TriggerEvent& t = s.triggers[c.slot].event;
    t.pattern_index = (t.pattern_index + c.pattern_shift) % kN;
    if (c.pattern >= -1) t.pattern_index = c.pattern;
    t.sequence = static_cast<uint64_t>(static_cast<int64_t>(t.sequence) + c.counter_shift);
    s.truth[c.slot].pattern = -1;
    const DriveResult r = Drive(Options(Mode::kTrigger), s);
    EXPECT_EQ(r.assigner.trigger_glitches, 1u);
    EXPECT_EQ(r.assigner.glitched_trigger, 1u);
    EXPECT_EQ(r.assigner.unknown, 1u);
    EXPECT_EQ(MissingGroups(r, 1000), std::vector<int>{50});
    EXPECT_EQ(r.mixed_groups, 0u);
  }
}

// The projector takes an extra trigger during the exposure of slot 52: its
// counter advances by 2 while its pattern advances by 1, so the patterns
// reported look sequential (0, 1, 2, 3, 4) but what the exposure saw is
// unknown. Trusting the patterns would complete the group 50..54 with that
// frame in it; the counter gives the glitch away and the group is lost (and
// slot 51, whose trigger the resynchronised chain no longer follows). The
// next trigger confirms the new counter phase: the cycle at 55 is whole.
TEST(PatternAssigner, ACounterSkipWithSequentialPatternsNeverYieldsAGroup) {
  Stream s = CleanStream({.slots = 1000});
  for (size_t slot = 52; slot < s.triggers.size(); ++slot) ++s.triggers[slot].event.sequence;
  s.truth[52].pattern = -1;
  const DriveResult r = Drive(Options(Mode::kTrigger), s);
  EXPECT_EQ(r.assigner.trigger_glitches, 1u);
  EXPECT_EQ(r.assigner.glitched_trigger, 2u);
  EXPECT_EQ(MissingGroups(r, 1000), std::vector<int>{50});
  EXPECT_EQ(r.mixed_groups, 0u);
  // The same stream with the frame tags the projector's patterns: the group
  // completes, mixed.
  for (Frame& f : s.frames) f.tag = s.triggers[f.slot].event.pattern_index;
  EXPECT_EQ(Drive(Options(Mode::kFrameTag), s).mixed_groups, 1u);
}

// Two faults in one slot: the projector shows pattern 3 again at slot 54 (a
// stutter: its phase shifts by one from there on) and that trigger's report
// is corrupted into 4, just what the chain expects. Slot 54 alone looks
// perfect; the next trigger (4 again) gives it away. Trusting slot 54 at once
// would complete 50..54 with pattern 3 twice; waiting for the next consistent
// trigger (which costs no latency: it also closes the window) distrusts it.
TEST(PatternAssigner, AReportMaskingAStutterIsCaughtByTheNextTrigger) {
  Stream s = CleanStream({.slots = 1001});
  for (int slot = 54; slot < static_cast<int>(s.truth.size()); ++slot) {
    const int k = slot - 1;  // the projector's phase, one behind from slot 54
    s.truth[slot] = {k % kN, k / kN};
    s.triggers[slot].event.pattern_index = k % kN;
  }
  s.triggers[54].event.pattern_index = 4;
  const DriveResult r = Drive(Options(Mode::kTrigger), s);
  EXPECT_EQ(r.assigner.trigger_glitches, 1u);  // slot 55: pattern 4 after 4
  EXPECT_EQ(r.assigner.glitched_trigger, 2u);  // 54 superseded, 55
  EXPECT_FALSE(r.group_starts.count(50));
  EXPECT_TRUE(LostCycles(s, r).empty());  // by truth 50..54 is 0, 1, 2, 3, 3: no cycle
  EXPECT_EQ(*r.group_starts.upper_bound(45), 56);
  EXPECT_EQ(r.mixed_groups, 0u);
}

// A missing trigger leaves its frame without one; a missing run of triggers
// does not desynchronise the chain (the counter says how many were missed).
TEST(PatternAssigner, MissingTriggersLoseTheirGroupsOnly) {
  Stream s = CleanStream({.slots = 1000});
  s.triggers.erase(s.triggers.begin() + 100, s.triggers.begin() + 113);  // slots 100..112
  const DriveResult r = Drive(Options(Mode::kTrigger), s);
  EXPECT_EQ(r.assigner.no_trigger, 13u);
  EXPECT_EQ(r.assigner.trigger_glitches, 0u);
  EXPECT_EQ(LostCycles(s, r), (std::vector<int>{100, 105, 110}));
  EXPECT_EQ(r.mixed_groups, 0u);
}

// ---------------------------------------------------------- timestamp faults

// The camera clock steps 2 ms at slot 52 (the projector may have lost step
// there: that exposure's truth is unknown). The group containing it is lost,
// and sync is regained at the next cycle start (55), on the new time base.
TEST(PatternAssigner, ATimestampJumpLosesItsGroupAndSyncResumesAtTheNextCycle) {
  Stream s = CleanStream({.slots = 1000});
  s.truth[52].pattern = -1;
  for (Frame& f : s.frames)
    if (f.slot >= 52) f.time_ns += 2'000'000;
  const DriveResult r = Drive(Options(Mode::kTimestamp), s);
  EXPECT_EQ(r.assigner.timestamp_jumps, 1u);
  EXPECT_EQ(r.assigner.unknown, 1u);
  EXPECT_EQ(r.tracker.groups, 199u);
  EXPECT_FALSE(r.group_starts.count(50));
  EXPECT_TRUE(r.group_starts.count(55));
  EXPECT_EQ(r.mixed_groups, 0u);
}

// A single frame 2 ms late (a spike, not a step): both its own delta and the
// next one are off the grid. At slot 52 only its group is lost; at slot 54
// (last of its cycle) the next frame, pattern 0 of the next cycle, is unknown
// too and sync resumes at 60.
TEST(PatternAssigner, ATimestampSpikeLosesTheGroupsOfBothDeltas) {
  for (int slot : {52, 54}) {
    SCOPED_TRACE(slot);
    Stream s = CleanStream({.slots = 1000});
    s.truth[slot].pattern = -1;
    FrameOfSlot(&s, slot)->time_ns += 2'000'000;
    const DriveResult r = Drive(Options(Mode::kTimestamp), s);
    EXPECT_EQ(r.assigner.timestamp_jumps, 2u);
    EXPECT_EQ(LostCycles(s, r), slot == 52 ? std::vector<int>{} : std::vector<int>{55});
    EXPECT_FALSE(r.group_starts.count(50));
    EXPECT_EQ(*r.group_starts.upper_bound(50), slot == 52 ? 55 : 60);
    EXPECT_EQ(r.mixed_groups, 0u);
  }
}

// A frame delivered again (same sequence) or a stale frame (sequence of slot
// 40) after slot 52: the sequence does not increase, that frame is unknown
// and breaks the group being formed; the next frame is on the grid again.
TEST(PatternAssigner, ATimestampSequenceThatDoesNotIncreaseIsUnknown) {
  for (int repeated : {52, 40}) {
    SCOPED_TRACE(repeated);
    Stream s = CleanStream({.slots = 1000});
    Frame again = *FrameOfSlot(&s, repeated);
    again.arrival_ns = FrameOfSlot(&s, 52)->arrival_ns;
    s.frames.insert(s.frames.begin() + 53, again);
    const DriveResult r = Drive(Options(Mode::kTimestamp), s);
    EXPECT_EQ(r.assigner.sequence_backwards, 1u);
    EXPECT_EQ(r.assigner.timestamp_jumps, 0u);
    EXPECT_EQ(LostCycles(s, r), std::vector<int>{50});
    EXPECT_EQ(r.mixed_groups, 0u);
  }
}

// ---------------------------------------------------------------- frame tags

TEST(PatternAssigner, FrameTagModeTrustsTheTagWithinRange) {
  PatternAssigner a(Options(Mode::kFrameTag));
  int pattern = 0;
  EXPECT_EQ(a.Assign(0, 0, 3, true, &pattern), Decision::kAssigned);  // never waits
  EXPECT_EQ(pattern, 3);
  EXPECT_EQ(a.Assign(1, 0, 5, true, &pattern), Decision::kUnknown);
  EXPECT_EQ(a.Assign(2, 0, -1, true, &pattern), Decision::kUnknown);
  EXPECT_EQ(pattern, -1);
  EXPECT_EQ(a.counters().invalid_tag, 2u);
}

// --------------------------------------------------------------- fault soups

// Time jitter of frames and of triggers in the soups: 0.4 ms each, so a
// frame and its trigger, or two consecutive frames, differ from the grid by
// at most 0.8 ms, within the 1.25 ms tolerance.
constexpr int64_t kJitter = 400'000;

struct Soup {
  Stream stream;
  std::vector<bool> faulty;  // slots some fault touched
  void Mark(int slot) {
    if (slot >= 0 && slot < static_cast<int>(faulty.size())) faulty[slot] = true;
  }
};

// Whole cycles (by truth) that no fault touched, nor the `margin` slots before.
std::vector<int> CleanCycles(const Soup& soup, int margin) {
  const Stream& s = soup.stream;
  std::vector<int> clean;
  for (int a = margin; a + kN <= static_cast<int>(s.truth.size()); ++a) {
    bool ok = true;
    for (int j = 0; ok && j < kN; ++j) ok = s.truth[a + j].pattern == j && s.truth[a + j].cycle == s.truth[a].cycle;
    for (int j = a - margin; ok && j < a + kN; ++j) ok = !soup.faulty[j];
    if (ok) clean.push_back(a);
  }
  return clean;
}

class Random {
 public:
  explicit Random(uint64_t seed) : engine_(seed) {}
  bool Chance(double p) { return static_cast<double>(engine_() >> 11) * 0x1p-53 < p; }
  int64_t Uniform(int64_t lo, int64_t hi) {
    return lo + static_cast<int64_t>(engine_() % static_cast<uint64_t>(hi - lo + 1));
  }

 private:
  std::mt19937_64 engine_;  // its sequence is fixed by the standard: the same soup everywhere
};

// Trigger mode: camera frames lost, triggers lost, repeated (at once or a few
// triggers later), spurious with another pattern, reporting a wrong pattern,
// an out-of-range pattern, a wrong counter or a time beyond tolerance; the
// projector restarting its cycle, showing a pattern twice or taking an extra
// trigger (counter +2, pattern +1); delivery latency drifting up to two
// frames; frame and trigger times jittering 0.4 ms each. Where the evidence
// about what the projector showed is inconsistent (bad reports, spurious
// triggers, extra triggers) the truth of that slot is unknown (-1): no group
// may contain it. Faults combine freely within a slot, but the slot after a
// faulty one has a good trigger: a run of faulty slots can mimic a benign
// event exactly (two bad reports before a stutter read as a truthful stutter
// earlier), which no assigner can tell apart; the good trigger after is the
// evidence.
Soup TriggerSoup(int slots, uint64_t seed) {
  Random rnd(seed);
  Soup soup;
  soup.faulty.assign(slots, false);
  Stream& s = soup.stream;
  int pattern = 2;
  int64_t cycle = 0, latency = 0, last_arrival = 0;
  uint64_t counter = kFirstCounter;
  bool may_fault = false;  // the previous slot's trigger was good (not at slot 0: nothing to check it against)
  for (int slot = 0; slot < slots; ++slot) {
    bool faulty = false;
    // A restart, a stutter or an extra trigger makes the chain resynchronise,
    // which distrusts the previous slot's trigger too.
    auto resync = [&] {
      faulty = true;
      soup.Mark(slot - 1);
      soup.Mark(slot);
    };
    if (may_fault && rnd.Chance(0.004)) {  // restart
      pattern = 0;
      ++cycle;
      resync();
    } else if (may_fault && rnd.Chance(0.003)) {  // the same pattern again
      resync();
    } else if (slot > 0 && ++pattern == kN) {
      pattern = 0;
      ++cycle;
    }
    s.truth.push_back({pattern, cycle});
    const int64_t grid = kT0 + slot * kPeriod;
    const int64_t exposure = grid + rnd.Uniform(-kJitter, kJitter);
    if (rnd.Chance(0.01)) {
      soup.Mark(slot);
    } else {
      s.frames.push_back({kFirstSequence + slot, exposure, -1, slot, exposure + kReadout});
    }
    latency = std::clamp<int64_t>(latency + rnd.Uniform(-1'000'000, 1'000'000), 0, 2 * kPeriod);
    if (slot > 0) {
      const bool extra_trigger = may_fault && rnd.Chance(0.003);
      counter += extra_trigger ? 2 : 1;
      if (extra_trigger) {
        s.truth[slot].pattern = -1;
        resync();
      }
    }
    TriggerEvent t{counter, grid + rnd.Uniform(-kJitter, kJitter), pattern};
    const int64_t arrival = std::max(last_arrival, t.time_ns + latency);
    last_arrival = arrival;
    bool deliver = true;
    const int64_t fault = may_fault ? rnd.Uniform(0, 999) : 1000;
    if (fault < 5) {
      deliver = false;
    } else if (fault < 10) {
      t.pattern_index = (pattern + static_cast<int>(rnd.Uniform(1, kN - 1))) % kN;
    } else if (fault < 12) {
      t.pattern_index = rnd.Chance(0.5) ? -1 : kN + static_cast<int>(rnd.Uniform(0, 3));
    } else if (fault < 15) {
      t.sequence += static_cast<uint64_t>(rnd.Chance(0.5) ? rnd.Uniform(1, 20) : -rnd.Uniform(1, 20));
    } else if (fault < 20) {
      t.time_ns += (rnd.Chance(0.5) ? 1 : -1) * rnd.Uniform(kTolerance + 500'000, kPeriod - kTolerance - 500'000);
    }
    if (fault >= 5 && fault < 15) s.truth[slot].pattern = -1;  // a bad report: what was shown is unknown
    if (fault < 20) {
      faulty = true;
      for (int j = -1; j <= 1; ++j) soup.Mark(slot + j);
    }
    if (deliver) s.triggers.push_back({t, arrival});
    if (deliver && rnd.Chance(0.01)) s.triggers.push_back({t, arrival + rnd.Uniform(0, 2 * kPeriod)});  // repeat
    if (may_fault && rnd.Chance(0.005)) {                                                               // spurious
      TriggerEvent x = t;
      x.pattern_index = (pattern + static_cast<int>(rnd.Uniform(1, kN - 1))) % kN;
      x.time_ns = grid + rnd.Uniform(-kJitter, kJitter);
      if (rnd.Chance(0.5)) x.sequence += static_cast<uint64_t>(rnd.Uniform(1, 100));
      s.triggers.push_back({x, arrival + rnd.Uniform(-1'000'000, 1'000'000)});
      s.truth[slot].pattern = -1;
      faulty = true;
      for (int j = -1; j <= 1; ++j) soup.Mark(slot + j);
    }
    may_fault = !faulty;
  }
  std::stable_sort(s.triggers.begin(), s.triggers.end(),
                   [](const Trigger& a, const Trigger& b) { return a.arrival_ns < b.arrival_ns; });
  return soup;
}

TEST(PatternAssigner, TriggerFaultSoupNeverMixesCyclesAndKeepsCleanCycles) {
  const Soup soup = TriggerSoup(20000, 20240611);
  const Stream& s = soup.stream;
  const DriveResult r = Drive(Options(Mode::kTrigger), s);
  EXPECT_EQ(r.mixed_groups, 0u);
  // Every cycle no fault touched (the 2 slots before included, where a bad
  // trigger can still sway the chain) is delivered.
  const std::vector<int> clean = CleanCycles(soup, 2);
  EXPECT_GT(clean.size(), 2000u);
  int lost_clean = 0;
  for (int a : clean) lost_clean += r.group_starts.count(a) ? 0 : 1;
  EXPECT_EQ(lost_clean, 0);
  EXPECT_GE(r.tracker.groups, clean.size());
  // The soup exercised every path.
  const PatternAssignerCounters& c = r.assigner;
  EXPECT_GT(c.duplicate_triggers, 100u);
  EXPECT_GT(c.trigger_glitches, 100u);
  EXPECT_GT(c.glitched_trigger, 50u);
  EXPECT_GT(c.ambiguous_trigger, 50u);
  EXPECT_GT(c.no_trigger, 100u);
  EXPECT_GT(c.waits, 1000u);
  EXPECT_GT(r.tracker.groups_dropped, 500u);
  std::printf(
      "trigger soup: %zu frames, %llu groups (%zu clean cycles, %llu mixed), %llu broken; %llu unknown: %llu no "
      "trigger, %llu ambiguous, %llu glitched; %llu duplicate triggers, %llu glitches\n",
      s.frames.size(), static_cast<unsigned long long>(r.tracker.groups), clean.size(),
      static_cast<unsigned long long>(r.mixed_groups), static_cast<unsigned long long>(r.tracker.groups_dropped),
      static_cast<unsigned long long>(c.unknown), static_cast<unsigned long long>(c.no_trigger),
      static_cast<unsigned long long>(c.ambiguous_trigger), static_cast<unsigned long long>(c.glitched_trigger),
      static_cast<unsigned long long>(c.duplicate_triggers), static_cast<unsigned long long>(c.trigger_glitches));
}

// Timestamp mode: frames lost, delivered twice or stale; the camera clock
// stepping or one frame spiking 2.1-4 ms (those exposures untrustworthy);
// jitter. A jump must exceed tolerance + 2 x jitter to be seen at all:
// smaller ones are within what the grid allows. Between two timing faults a
// good frame is delivered: otherwise two faults that cancel (a spike then a
// step of its size, two opposite steps around a lost frame) leave the same
// timestamps as one fault or none, which timestamps cannot tell apart.
constexpr int64_t kJumpMin = kTolerance + 2 * kJitter + 50'000;
Soup TimestampSoup(int slots, uint64_t seed) {
  Random rnd(seed);
  Soup soup;
  soup.faulty.assign(slots, false);
  Stream& s = soup.stream;
  int64_t step = 0;
  bool timing_fault_allowed = false;  // a good frame was delivered since the last timing fault (or the start)
  for (int slot = 0; slot < slots; ++slot) {
    s.truth.push_back({slot % kN, slot / kN});
    int64_t spike = 0;
    bool timing_fault = false;
    if (timing_fault_allowed && rnd.Chance(0.004)) {
      step += (rnd.Chance(0.5) ? 1 : -1) * rnd.Uniform(kJumpMin, 4'000'000);
      timing_fault = true;
      s.truth[slot].pattern = -1;
      soup.Mark(slot);
    } else if (timing_fault_allowed && rnd.Chance(0.003)) {
      spike = (rnd.Chance(0.5) ? 1 : -1) * rnd.Uniform(kJumpMin, 4'000'000);
      timing_fault = true;
      s.truth[slot].pattern = -1;
      soup.Mark(slot);
      soup.Mark(slot + 1);
    }
    if (timing_fault) timing_fault_allowed = false;
    const int64_t t = kT0 + slot * kPeriod + step + spike + rnd.Uniform(-kJitter, kJitter);
    if (rnd.Chance(0.01)) {
      soup.Mark(slot);
      continue;
    }
    s.frames.push_back({kFirstSequence + slot, t, -1, slot, t + kReadout});
    if (!timing_fault) timing_fault_allowed = true;
    if (rnd.Chance(0.005)) {
      s.frames.push_back(s.frames.back());
      soup.Mark(slot);
    } else if (slot >= 10 && rnd.Chance(0.003)) {
      const Frame* stale = FrameOfSlot(&s, slot - static_cast<int>(rnd.Uniform(1, 10)));
      if (stale) {
        Frame f = *stale;
        f.arrival_ns = t + kReadout;
        s.frames.push_back(f);
        soup.Mark(slot);
      }
    }
  }
  return soup;
}

TEST(PatternAssigner, TimestampFaultSoupNeverMixesCyclesAndKeepsCleanCycles) {
  const Soup soup = TimestampSoup(20000, 77);
  const DriveResult r = Drive(Options(Mode::kTimestamp), soup.stream);
  EXPECT_EQ(r.mixed_groups, 0u);
  const std::vector<int> clean = CleanCycles(soup, 1);
  EXPECT_GT(clean.size(), 2500u);
  int lost_clean = 0;
  for (int a : clean) lost_clean += r.group_starts.count(a) ? 0 : 1;
  EXPECT_EQ(lost_clean, 0);
  EXPECT_GT(r.assigner.timestamp_jumps, 50u);
  EXPECT_GT(r.assigner.sequence_backwards, 50u);
  EXPECT_GT(r.tracker.groups_dropped, 300u);
  std::printf(
      "timestamp soup: %zu frames, %llu groups (%zu clean cycles, %llu mixed), %llu broken; %llu timestamp "
      "jumps, %llu sequences backwards\n",
      soup.stream.frames.size(), static_cast<unsigned long long>(r.tracker.groups), clean.size(),
      static_cast<unsigned long long>(r.mixed_groups), static_cast<unsigned long long>(r.tracker.groups_dropped),
      static_cast<unsigned long long>(r.assigner.timestamp_jumps),
      static_cast<unsigned long long>(r.assigner.sequence_backwards));
}

// ------------------------------------------------------------ options, names

TEST(PatternAssigner, OptionsNameTheFieldAtFault) {
  std::string error;
  EXPECT_TRUE(PatternAssignerOptions().IsValid(&error));
  auto check = [&](auto mutate, const char* field) {
    PatternAssignerOptions o;
    mutate(o);
    error.clear();
    EXPECT_FALSE(o.IsValid(&error)) << field;
    EXPECT_NE(error.find(field), std::string::npos) << error;
  };
  check([](PatternAssignerOptions& o) { o.pattern_count = 0; }, "pattern_count");
  check([](PatternAssignerOptions& o) { o.pattern_count = 65; }, "pattern_count");
  check([](PatternAssignerOptions& o) { o.frame_period_ns = 0; }, "frame_period_ns");
  check([](PatternAssignerOptions& o) { o.tolerance_ns = -1; }, "tolerance_ns");
  check([](PatternAssignerOptions& o) { o.tolerance_ns = 2'500'000; }, "tolerance_ns");  // half a period
  check([](PatternAssignerOptions& o) { o.sequence_phase = 5; }, "sequence_phase");
  check([](PatternAssignerOptions& o) { o.sequence_phase = -1; }, "sequence_phase");
  PatternAssignerOptions o;
  o.tolerance_ns = 2'499'999;
  EXPECT_TRUE(o.IsValid(nullptr));
}

TEST(PatternAssigner, ParsesPatternSourceNames) {
  for (Mode mode : kAllModes) {
    const Expected<Mode> parsed = ParsePatternSource(PatternSourceName(mode));
    ASSERT_TRUE(parsed.ok());
    EXPECT_EQ(*parsed, mode);
  }
  const Expected<Mode> bad = ParsePatternSource("triggers");
  EXPECT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find("\"triggers\""), std::string::npos);
  EXPECT_NE(bad.message().find("frame, trigger or timestamp"), std::string::npos);
}

}  // namespace
}  // namespace articula::sync
