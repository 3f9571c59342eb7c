#include "clients/cli/speech_script.h"

#include <cmath>
#include <fstream>

#include "pipeline/speech/festival.h"

namespace articula::cli {

Expected<std::vector<std::string>> ReadSentences(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Status::Error(path + ": cannot open sentence file");
  std::vector<std::string> out;
  for (std::string line; std::getline(in, line);) {
    const size_t a = line.find_first_not_of(" \t\r");
    if (a == std::string::npos || line[a] == '#') continue;
    const size_t b = line.find_last_not_of(" \t\r");
    out.push_back(line.substr(a, b - a + 1));
  }
  if (out.empty()) return Status::Error(path + ": no sentences (expected one per line)");
  return out;
}

Expected<SpeechScript> BuildSpeechScript(const std::vector<std::string>& sentences, double seconds, double pause_s,
                                         const std::function<void(int, const std::string&)>& progress) {
  SpeechScript s;
  double t = 0;
  for (size_t i = 0; i < sentences.size(); ++i) {
    if (seconds > 0 && t >= seconds) break;
    if (progress) progress(static_cast<int>(i), sentences[i]);
    auto u = speech::Synthesize(sentences[i]);
    if (!u) return Status::Error("sentence " + std::to_string(i + 1) + ": " + u.message());
    if (u->audio.channels != 1) return Status::Error("festival: expected mono audio");
    if (s.audio.sample_rate_hz == 0) s.audio.sample_rate_hz = u->audio.sample_rate_hz;
    if (u->audio.sample_rate_hz != s.audio.sample_rate_hz)
      return Status::Error("festival: sample rate changed between sentences");
    // Start on a sample boundary so audio and phones share one clock.
    const size_t first = static_cast<size_t>(std::llround(t * s.audio.sample_rate_hz));
    s.audio.samples.resize(first, 0);
    s.audio.samples.insert(s.audio.samples.end(), u->audio.samples.begin(), u->audio.samples.end());
    const double start = static_cast<double>(first) / s.audio.sample_rate_hz;
    const double end = start + u->audio.duration_s();
    if (!s.phones.empty() && s.phones.back().end_s < start) s.phones.push_back({"pau", s.phones.back().end_s, start});
    if (s.phones.empty() && start > 0) s.phones.push_back({"pau", 0, start});
    for (const speech::Phone& p : u->phones) s.phones.push_back({p.name, start + p.start_s, start + p.end_s});
    s.transcript.push_back({sentences[i], static_cast<int64_t>(std::llround(start * 1e9)),
                            static_cast<int64_t>(std::llround(end * 1e9))});
    t = end + pause_s;
  }
  s.duration_s = seconds > 0 ? seconds : s.audio.duration_s();
  for (io::TranscriptEntry& e : s.transcript)
    e.end_ns = std::min<int64_t>(e.end_ns, static_cast<int64_t>(std::llround(s.duration_s * 1e9)));
  const size_t total = static_cast<size_t>(std::llround(s.duration_s * s.audio.sample_rate_hz));
  s.audio.samples.resize(total, 0);
  if (s.phones.empty() || s.phones.back().end_s < s.duration_s)
    s.phones.push_back({"pau", s.phones.empty() ? 0.0 : s.phones.back().end_s, s.duration_s});
  return s;
}

}  // namespace articula::cli
