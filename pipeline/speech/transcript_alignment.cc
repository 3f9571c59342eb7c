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

Expected<TranscriptAlignment> AlignTranscript(Aligner& aligner, std::span<const int16_t> audio,
                                              const std::vector<TimedText>& entries) {
  const double duration = static_cast<double>(audio.size()) / kRate;
  for (size_t i = 0; i < entries.size(); ++i) {
    const TimedText& e = entries[i];
    if (e.end_s < e.start_s || e.start_s >= duration || e.end_s <= 0)
      return Status::Error("transcript entry " + std::to_string(i + 1) + " (" + Seconds(e.start_s) + " to " +
                           Seconds(e.end_s) + ") is outside the audio (0 to " + Seconds(duration) + ")");
    if (i > 0 && e.start_s < entries[i - 1].start_s)
      return Status::Error("transcript entry " + std::to_string(i + 1) + " starts before the entry before it");
  }
  TranscriptAlignment r;
  r.alignment.duration_s = duration;
  for (size_t i = 0; i < entries.size(); ++i) {
    const double from = i == 0 ? 0 : 0.5 * (entries[i - 1].end_s + entries[i].start_s);
    const double to = i + 1 == entries.size() ? duration : 0.5 * (entries[i].end_s + entries[i + 1].start_s);
    const size_t a = static_cast<size_t>(std::clamp(std::lround(std::max(from, 0.0) * kRate), 0L, static_cast<long>(audio.size())));
    const size_t b = static_cast<size_t>(std::clamp(std::lround(std::min(to, duration) * kRate), static_cast<long>(a), static_cast<long>(audio.size())));
    const double offset = static_cast<double>(a) / kRate;
    AppendSilence(&r.alignment, offset);
    Alignment partial;
    // The recording may stop mid-sentence: the last entry's text may run
    // past the audio when it reaches the end.
    const bool cut = i + 1 == entries.size() && entries[i].end_s >= duration - kCutMarginS;
    auto part = aligner.Align(audio.subspan(a, b - a), entries[i].text, &partial,
                              cut ? TextEnd::kMayRunPastAudio : TextEnd::kInAudio);
    if (part) {
      if (!part->unaligned_words.empty())
        r.cut_entry = "entry " + std::to_string(i + 1) + " (" + Seconds(offset) + ") is cut off by the end of the recording: " +
                      std::to_string(part->words.size()) + " of " +
                      std::to_string(part->words.size() + part->unaligned_words.size()) + " words aligned";
      Append(&r.alignment, *part, offset);
    } else {
      r.problems.push_back("entry " + std::to_string(i + 1) + " (" + Seconds(offset) + "): " + part.message());
      // Its words stay unaligned; its stretch is silence, not guessed phones.
      if (partial.words.empty() && partial.unaligned_words.empty()) {
        auto words = SplitWords(entries[i].text);
        if (words)
          for (const TextWord& w : *words) r.alignment.unaligned_words.push_back(w.text);
      } else {
        for (const AlignedWord& w : partial.words) r.alignment.unaligned_words.push_back(w.text);
        r.alignment.unaligned_words.insert(r.alignment.unaligned_words.end(), partial.unaligned_words.begin(),
                                           partial.unaligned_words.end());
      }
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
