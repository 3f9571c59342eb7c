#include "pipeline/speech/speech_coverage.h"

#include <algorithm>
#include <cmath>

namespace articula::speech {

namespace {

constexpr int kHop = 160, kWindow = 400;  // 10 ms and 25 ms at 16 kHz
constexpr double kFrameS = 0.01;

float Percentile(std::vector<float> v, double q) {
  if (v.empty()) return 0;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

}  // namespace

std::vector<float> FrameLevelsDb(std::span<const int16_t> audio) {
  std::vector<float> levels;
  for (size_t start = 0; start < audio.size(); start += kHop) {
    const size_t end = std::min(audio.size(), start + kWindow);
    double sum = 0;
    for (size_t i = start; i < end; ++i) sum += static_cast<double>(audio[i]) * audio[i];
    const double rms = std::sqrt(sum / static_cast<double>(end - start)) / 32768.0;
    levels.push_back(static_cast<float>(20 * std::log10(std::max(rms, 1e-6))));  // -120 dB for digital silence
  }
  return levels;
}

Coverage CheckCoverage(const Alignment& alignment, std::span<const int16_t> audio, const CoverageOptions& options) {
  Coverage c;
  const std::vector<float> levels = FrameLevelsDb(audio);
  if (levels.empty()) return c;
  c.floor_db = Percentile(levels, 0.10);
  c.speech_db = Percentile(levels, 0.95);
  if (c.speech_db - c.floor_db < options.min_range_db) return c;
  c.judged = true;
  const double loud = std::max(0.5 * (c.floor_db + c.speech_db), c.speech_db - options.loud_within_db);
  const auto frame_of = [&](double t) {
    return std::clamp(static_cast<size_t>(std::lround(t / kFrameS)), size_t{0}, levels.size());
  };
  const size_t min_run = static_cast<size_t>(std::lround(options.min_run_s / kFrameS));
  for (const AlignedPhone& p : alignment.phones) {
    if (p.word >= 0) continue;
    size_t run_start = 0, run = 0;
    const size_t a = frame_of(p.start_s), b = frame_of(p.end_s);
    for (size_t f = a; f <= b; ++f) {
      if (f < b && levels[f] > loud) {
        if (run++ == 0) run_start = f;
        continue;
      }
      if (run >= min_run) c.speech_in_silence.emplace_back(run_start * kFrameS, (run_start + run) * kFrameS);
      run = 0;
    }
  }
  for (size_t w = 0; w < alignment.words.size(); ++w) {
    const AlignedWord& word = alignment.words[w];
    const size_t a = frame_of(word.start_s), b = frame_of(word.end_s);
    bool heard = false;
    for (size_t f = a; f < b && !heard; ++f) heard = levels[f] > loud;
    if (!heard) c.silent_words.push_back(static_cast<int>(w));
  }
  return c;
}

}  // namespace articula::speech
