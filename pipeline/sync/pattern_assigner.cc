#include "pipeline/sync/pattern_assigner.h"

#include <limits>

namespace articula::sync {
namespace {

using Mode = PatternAssignerOptions::Mode;

// |a - b| <= tolerance without overflow for any two times: the difference of
// two int64 always fits in uint64.
bool Near(int64_t a, int64_t b, int64_t tolerance) {
  const uint64_t d = a >= b ? static_cast<uint64_t>(a) - static_cast<uint64_t>(b)
                            : static_cast<uint64_t>(b) - static_cast<uint64_t>(a);
  return d <= static_cast<uint64_t>(tolerance);
}

// a - b > tolerance, likewise.
bool LaterBeyond(int64_t a, int64_t b, int64_t tolerance) {
  return a > b && static_cast<uint64_t>(a) - static_cast<uint64_t>(b) > static_cast<uint64_t>(tolerance);
}

int64_t SaturatingAdd(int64_t a, int64_t b) {
  int64_t sum = 0;
  if (!__builtin_add_overflow(a, b, &sum)) return sum;
  return b > 0 ? std::numeric_limits<int64_t>::max() : std::numeric_limits<int64_t>::min();
}

}  // namespace

bool PatternAssignerOptions::IsValid(std::string* error) const {
  auto fail = [error](std::string message) {
    if (error) *error = "pattern assigner: " + std::move(message);
    return false;
  };
  if (mode != Mode::kFrameTag && mode != Mode::kTrigger && mode != Mode::kTimestamp) {
    return fail("mode must be frame, trigger or timestamp");
  }
  if (pattern_count < 1 || pattern_count > 64) {
    return fail("pattern_count must be 1..64, got " + std::to_string(pattern_count));
  }
  if (frame_period_ns <= 0) return fail("frame_period_ns must be positive, got " + std::to_string(frame_period_ns));
  if (tolerance_ns < 0 || tolerance_ns >= frame_period_ns - tolerance_ns) {
    return fail("tolerance_ns must be >= 0 and below half of frame_period_ns (" + std::to_string(frame_period_ns) +
                "), got " + std::to_string(tolerance_ns));
  }
  if (sequence_phase < 0 || sequence_phase >= pattern_count) {
    return fail("sequence_phase must be 0..pattern_count-1 (" + std::to_string(pattern_count - 1) + "), got " +
                std::to_string(sequence_phase));
  }
  return true;
}

Expected<PatternAssignerOptions::Mode> ParsePatternSource(std::string_view name) {
  if (name == "frame") return Mode::kFrameTag;
  if (name == "trigger") return Mode::kTrigger;
  if (name == "timestamp") return Mode::kTimestamp;
  return Status::Error("pattern source \"" + std::string(name) + "\": expected frame, trigger or timestamp");
}

const char* PatternSourceName(PatternAssignerOptions::Mode mode) {
  switch (mode) {
    case Mode::kFrameTag:
      return "frame";
    case Mode::kTrigger:
      return "trigger";
    case Mode::kTimestamp:
      return "timestamp";
  }
  return "?";
}

PatternAssigner::PatternAssigner(const PatternAssignerOptions& options) : options_(options) {
  // Invalid options are a caller bug; keep the arithmetic defined regardless.
  if (options_.pattern_count < 1) options_.pattern_count = 1;
  if (options_.sequence_phase < 0 || options_.sequence_phase >= options_.pattern_count) options_.sequence_phase = 0;
}

bool PatternAssigner::OnGrid(int64_t from_ns, int64_t to_ns, uint64_t steps, int64_t tolerance_ns) const {
  // Beyond this many periods the expected delta would not fit; so long a gap
  // is no evidence of step anyway.
  const uint64_t max_steps = static_cast<uint64_t>(std::numeric_limits<int64_t>::max() / 2 / options_.frame_period_ns);
  if (steps > max_steps) return false;
  const int64_t delta_ns = static_cast<int64_t>(static_cast<uint64_t>(to_ns) - static_cast<uint64_t>(from_ns));
  return Near(delta_ns, static_cast<int64_t>(steps) * options_.frame_period_ns, tolerance_ns);
}

bool PatternAssigner::Follows(const ChainLink& link, const TriggerEvent& trigger) const {
  if (!link.valid) return true;
  if (trigger.sequence <= link.sequence) return false;
  const uint64_t steps = trigger.sequence - link.sequence;
  const uint64_t n = static_cast<uint64_t>(options_.pattern_count);
  const uint64_t expected = (static_cast<uint64_t>(link.pattern_index) + steps % n) % n;
  // Either trigger may be off its grid time by the tolerance.
  return static_cast<uint64_t>(trigger.pattern_index) == expected &&
         OnGrid(link.time_ns, trigger.time_ns, steps, 2 * options_.tolerance_ns);
}

PatternAssigner::HeldTrigger* PatternAssigner::HeldAccepted() {
  if (!accepted_.valid || accepted_slot_ < 0) return nullptr;
  HeldTrigger& held = history_[accepted_slot_];
  // Unless 64 glitches since have overwritten it.
  if (held.event.sequence != accepted_.sequence || held.event.time_ns != accepted_.time_ns) return nullptr;
  return &held;
}

void PatternAssigner::Accept(const TriggerEvent& trigger, Trust previous_becomes) {
  if (HeldTrigger* previous = HeldAccepted()) previous->trust = previous_becomes;
  accepted_ = {true, trigger.sequence, trigger.time_ns, trigger.pattern_index};
  accepted_slot_ = history_next_;  // where AddTrigger holds it
  candidate_.valid = false;
}

void PatternAssigner::AddTrigger(const TriggerEvent& trigger) {
  if (options_.mode != Mode::kTrigger) return;
  for (int i = 0; i < history_size_; ++i) {
    const TriggerEvent& held = history_[i].event;
    if (held.sequence == trigger.sequence && held.time_ns == trigger.time_ns &&
        held.pattern_index == trigger.pattern_index) {
      ++counters_.duplicate_triggers;
      return;
    }
  }
  Trust trust = Trust::kPending;
  if (trigger.pattern_index < 0 || trigger.pattern_index >= options_.pattern_count) {
    trust = Trust::kGlitch;  // neither accepted nor a candidate: nothing can follow it
  } else if (Follows(accepted_, trigger)) {
    Accept(trigger, Trust::kConfirmed);
  } else if (candidate_.valid && Follows(candidate_, trigger)) {
    Accept(trigger, Trust::kSuperseded);
  } else {
    trust = Trust::kGlitch;
    candidate_ = {true, trigger.sequence, trigger.time_ns, trigger.pattern_index};
  }
  if (trust == Trust::kGlitch) {
    HeldTrigger* previous = HeldAccepted();
    if (previous && previous->trust == Trust::kPending) previous->trust = Trust::kContested;
  }
  if (trust == Trust::kGlitch) ++counters_.trigger_glitches;
  ++counters_.triggers;

  HeldTrigger& slot = history_[history_next_];
  slot.event = trigger;
  slot.exposure_ns = SaturatingAdd(trigger.time_ns, options_.trigger_offset_ns);
  slot.trust = trust;
  history_next_ = (history_next_ + 1) % kTriggerHistory;
  if (history_size_ < kTriggerHistory) ++history_size_;
  if (!any_trigger_ || slot.exposure_ns > latest_exposure_ns_) latest_exposure_ns_ = slot.exposure_ns;
  any_trigger_ = true;
}

PatternAssigner::Decision PatternAssigner::Assigned(int value, int* pattern) {
  ++counters_.assigned;
  *pattern = value;
  return Decision::kAssigned;
}

PatternAssigner::Decision PatternAssigner::Unknown(uint64_t* reason, int* pattern) {
  ++*reason;
  ++counters_.unknown;
  *pattern = -1;
  return Decision::kUnknown;
}

PatternAssigner::Decision PatternAssigner::Assign(uint64_t sequence, int64_t sensor_time_ns, int frame_tag,
                                                  bool may_wait, int* pattern) {
  switch (options_.mode) {
    case Mode::kFrameTag:
      if (frame_tag < 0 || frame_tag >= options_.pattern_count) return Unknown(&counters_.invalid_tag, pattern);
      return Assigned(frame_tag, pattern);
    case Mode::kTrigger:
      return AssignFromTrigger(sensor_time_ns, may_wait, pattern);
    case Mode::kTimestamp:
      return AssignFromTimestamp(sequence, sensor_time_ns, pattern);
  }
  return Unknown(&counters_.invalid_tag, pattern);
}

PatternAssigner::Decision PatternAssigner::AssignFromTrigger(int64_t sensor_time_ns, bool may_wait, int* pattern) {
  const int64_t tolerance = options_.tolerance_ns;
  int matches = 0;
  const HeldTrigger* match = nullptr;
  for (int i = 0; i < history_size_; ++i) {
    if (!Near(sensor_time_ns, history_[i].exposure_ns, tolerance)) continue;
    ++matches;
    match = &history_[i];
  }
  const bool window_open = !(any_trigger_ && LaterBeyond(latest_exposure_ns_, sensor_time_ns, tolerance));
  const bool unconfirmed = matches == 1 && (match->trust == Trust::kPending || match->trust == Trust::kContested);
  if (may_wait && (window_open || unconfirmed)) {
    ++counters_.waits;
    *pattern = -1;
    return Decision::kWait;
  }
  if (matches == 0) return Unknown(&counters_.no_trigger, pattern);
  if (matches > 1) return Unknown(&counters_.ambiguous_trigger, pattern);
  if (match->trust == Trust::kGlitch || match->trust == Trust::kSuperseded) {
    return Unknown(&counters_.glitched_trigger, pattern);
  }
  if (match->trust == Trust::kContested) return Unknown(&counters_.unconfirmed_trigger, pattern);
  return Assigned(match->event.pattern_index, pattern);
}

PatternAssigner::Decision PatternAssigner::AssignFromTimestamp(uint64_t sequence, int64_t sensor_time_ns,
                                                               int* pattern) {
  const bool first = !have_last_frame_;
  const uint64_t last_sequence = last_sequence_;
  const int64_t last_time_ns = last_time_ns_;
  // The next frame is checked against this one whatever it is: after a jump
  // the new time base holds, after a counter reset the new counter does.
  have_last_frame_ = true;
  last_sequence_ = sequence;
  last_time_ns_ = sensor_time_ns;

  if (!first) {
    if (sequence <= last_sequence) return Unknown(&counters_.sequence_backwards, pattern);
    if (!OnGrid(last_time_ns, sensor_time_ns, sequence - last_sequence, options_.tolerance_ns)) {
      return Unknown(&counters_.timestamp_jumps, pattern);
    }
  }
  const uint64_t n = static_cast<uint64_t>(options_.pattern_count);
  return Assigned(static_cast<int>((sequence % n + static_cast<uint64_t>(options_.sequence_phase)) % n), pattern);
}

}  // namespace articula::sync
