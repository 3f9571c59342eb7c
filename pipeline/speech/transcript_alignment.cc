#include "pipeline/speech/transcript_alignment.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "pipeline/speech/arpabet.h"
#include "pipeline/speech/text_words.h"

namespace articula::speech {

namespace {

constexpr int kRate = 16000;
constexpr double kCutMarginS = 0.1;  // an entry ending this near the audio's end may be cut off

std::string Seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f s", s);
  return buf;
}

void AppendSilence(Alignment* a, double until) {
  const double from = a->phones.empty() ? 0 : a->phones.back().end_s;
  if (until <= from) return;
  if (!a->phones.empty() && a->phones.back().phone == kSilence)
    a->phones.back().end_s = until;
  else
    a->phones.push_back({kSilence, from, until, -1});
}

// Appends `part`, aligned on audio starting at `offset` seconds.
void Append(Alignment* out, const Alignment& part, double offset) {
  const int word_base = static_cast<int>(out->words.size());
  for (const AlignedPhone& p : part.phones) {
    AlignedPhone q = p;
    q.start_s += offset;
    q.end_s += offset;
    if (q.word >= 0) q.word += word_base;
    if (q.phone == kSilence) {
      AppendSilence(out, q.end_s);
      continue;
    }
    if (!out->phones.empty()) q.start_s = out->phones.back().end_s;
    out->phones.push_back(q);
  }
  for (AlignedWord w : part.words) {
    w.start_s += offset;
    w.end_s += offset;
    w.first_phone = -1;
    out->words.push_back(w);
  }
  out->unaligned_words.insert(out->unaligned_words.end(), part.unaligned_words.begin(), part.unaligned_words.end());
}

}  // namespace

namespace {

// The words of an entry that is not aligned, into unaligned_words.
void LeaveUnaligned(const std::string& text, Alignment* out) {
  auto words = SplitWords(text);
  if (words)
    for (const TextWord& w : *words) out->unaligned_words.push_back(w.text);
}

}  // namespace

Expected<TranscriptAlignment> AlignTranscript(Aligner& aligner, std::span<const int16_t> audio,
                                              const std::vector<TimedText>& entries) {
  const double duration = static_cast<double>(audio.size()) / kRate;
  for (size_t i = 0; i < entries.size(); ++i)
    if (!(entries[i].end_s >= entries[i].start_s))
      return Status::Error("transcript entry " + std::to_string(i + 1) + " ends (" + Seconds(entries[i].end_s) +
                           ") before it starts (" + Seconds(entries[i].start_s) + ")");
  // In time order; entries outside the audio (a session cut short, or
  // started late) cannot be aligned, but lose nothing else.
  std::vector<size_t> order(entries.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t x, size_t y) { return entries[x].start_s < entries[y].start_s; });
  TranscriptAlignment r;
  r.alignment.duration_s = duration;
  std::vector<size_t> inside;
  for (size_t i : order) {
    const TimedText& e = entries[i];
    if (e.start_s >= duration || e.end_s <= 0) {
      r.warnings.push_back("entry " + std::to_string(i + 1) + " (" + Seconds(e.start_s) + " to " + Seconds(e.end_s) +
                           ") is outside the recorded audio (0 to " + Seconds(duration) + "): its words are not aligned");
      LeaveUnaligned(e.text, &r.alignment);
      continue;
    }
    inside.push_back(i);
  }
  size_t previous_end = 0;  // samples: stretches never overlap, even when entries do
  for (size_t k = 0; k < inside.size(); ++k) {
    const TimedText& e = entries[inside[k]];
    const std::string name = "entry " + std::to_string(inside[k] + 1);
    const double from = k == 0 ? 0 : 0.5 * (entries[inside[k - 1]].end_s + e.start_s);
    const double to = k + 1 == inside.size() ? duration : 0.5 * (e.end_s + entries[inside[k + 1]].start_s);
    const size_t a = std::max(previous_end, static_cast<size_t>(std::clamp(std::lround(std::max(from, 0.0) * kRate), 0L,
                                                                             static_cast<long>(audio.size()))));
    const size_t b = std::max(a, static_cast<size_t>(std::clamp(std::lround(std::min(to, duration) * kRate), 0L,
                                                                  static_cast<long>(audio.size()))));
    previous_end = b;
    const double offset = static_cast<double>(a) / kRate;
    AppendSilence(&r.alignment, offset);
    if (b == a) {
      r.problems.push_back(name + " (" + Seconds(offset) + "): no audio of its own (it overlaps the entries around it)");
      LeaveUnaligned(e.text, &r.alignment);
      continue;
    }
    // The recording may stop mid-sentence: an entry reaching the audio's
    // end may run past it.
    const bool cut = b == audio.size() && e.end_s >= duration - kCutMarginS;
    Alignment partial;
    auto part = aligner.Align(audio.subspan(a, b - a), e.text, &partial,
                              cut ? TextEnd::kMayRunPastAudio : TextEnd::kInAudio);
    if (part) {
      if (!part->unaligned_words.empty())
        r.warnings.push_back(name + " (" + Seconds(offset) + ") is cut off by the end of the recording: " +
                             std::to_string(part->words.size()) + " of " +
                             std::to_string(part->words.size() + part->unaligned_words.size()) + " words aligned");
      Append(&r.alignment, *part, offset);
    } else {
      r.problems.push_back(name + " (" + Seconds(offset) + "): " + part.message());
      // Its words stay unaligned; its stretch is silence, not guessed phones.
      LeaveUnaligned(e.text, &r.alignment);
    }
    AppendSilence(&r.alignment, static_cast<double>(b) / kRate);
  }
  AppendSilence(&r.alignment, duration);
  // Word -> phone indices in the merged tiers.
  for (size_t p = 0; p < r.alignment.phones.size(); ++p) {
    const int w = r.alignment.phones[p].word;
    if (w < 0) continue;
    AlignedWord& word = r.alignment.words[static_cast<size_t>(w)];
    if (word.first_phone < 0) {
      word.first_phone = static_cast<int>(p);
      word.phone_count = 0;
    }
    ++word.phone_count;
  }
  return r;
}

}  // namespace articula::speech
