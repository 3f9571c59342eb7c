#include "pipeline/reconstruct/session_labels.h"

#include <algorithm>

#include "pipeline/speech/resample.h"
#include "pipeline/speech/transcript_alignment.h"

namespace articula::reconstruct {

Expected<SessionLabelling> LabelSession(const std::string& path, speech::Aligner& aligner,
                                        const speech::VisemeTable& visemes, const SessionLabelOptions& options) {
  auto rec = ReadSessionSpeech(path);
  if (!rec) return rec.status();
  SessionLabelling out;
  if (!rec->warning.empty()) out.warnings.push_back(rec->warning);
  auto mono = speech::ToMono(rec->audio);
  if (!mono) return Status::Error(path + ": " + mono.message());
  out.audio_s = static_cast<double>(mono->size()) / speech::kRecognitionRateHz;
  std::vector<speech::TimedText> entries;
  for (const io::TranscriptEntry& e : rec->transcript)
    entries.push_back({e.text, static_cast<double>(e.start_ns - rec->origin_ns) * 1e-9,
                       static_cast<double>(e.end_ns - rec->origin_ns) * 1e-9});
  out.has_transcript = !entries.empty();
  if (out.has_transcript) {
    auto r = speech::AlignTranscript(aligner, *mono, entries);
    if (!r) return Status::Error(path + ": " + r.message());
    out.alignment = std::move(r->alignment);
    out.warnings.insert(out.warnings.end(), r->warnings.begin(), r->warnings.end());
    out.problems = std::move(r->problems);
  }
  out.labels = speech::LabelFrames(out.alignment, rec->origin_ns, rec->frames, visemes);
  // Spans of placed, matched words widened by the margin, merged in time order.
  std::vector<std::pair<double, double>> spans;
  for (const speech::AlignedWord& w : out.alignment.words)
    if (w.matched) spans.emplace_back(w.start_s - options.speech_margin_s, w.end_s + options.speech_margin_s);
  std::sort(spans.begin(), spans.end());
  out.in_speech.resize(out.labels.size());
  for (size_t i = 0; i < out.labels.size(); ++i) {
    const double t = static_cast<double>(out.labels[i].time_ns - rec->origin_ns) * 1e-9;
    auto it = std::upper_bound(spans.begin(), spans.end(), std::make_pair(t, 1e300));
    bool inside = false;
    // Spans overlap after widening: look back over those that start before t.
    for (auto j = it; j != spans.begin();) {
      --j;
      if (j->second >= t) {
        inside = true;
        break;
      }
      if (j->first < t - 60) break;  // no word lasts a minute
    }
    out.in_speech[i] = inside && out.labels[i].phone_index >= 0;
  }
  return out;
}

}  // namespace articula::reconstruct
