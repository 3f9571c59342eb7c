// Speech alignment speed and memory (docs/PERFORMANCE.md).
//
//   articula_bench_align [Google Benchmark flags]
//     BM_AlignFiveSeconds: two Harvard sentences spoken by Festival (5.3 s)
//       aligned with their text; counter rtf = wall time / audio time.
//     BM_AlignHumanSpeech: alsa-utils' Front_Center.wav (1.4 s, a person).
//     BM_RecognizePhones: the 5.3 s without text (phonetic mode).
//   articula_bench_align --long SECONDS
//     one JSON line: the 5.3 s utterance repeated to SECONDS of audio and
//     aligned with its repeated text, the peak resident memory, and how much
//     of it is the audio itself. Run it at several lengths: the decoder
//     works window by window, so memory beyond the audio must stay flat.
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include <benchmark/benchmark.h>

#include "pipeline/speech/festival.h"
#include "pipeline/io/wav_io.h"
#include "pipeline/speech/aligner.h"
#include "pipeline/speech/resample.h"

namespace {

using namespace articula;

constexpr const char* kText = "Rice is often served in round bowls. The boy was there when the sun rose.";

struct Speech {
  std::vector<int16_t> audio;
  std::string text;
  double seconds = 0;
};

const Speech& FiveSeconds() {
  static const Speech s = [] {
    Speech out;
    auto u = speech::Synthesize(kText);
    if (!u) {
      std::fprintf(stderr, "bench_align: %s\n", u.message().c_str());
      std::exit(1);
    }
    out.audio = *speech::ToMono(u->audio);
    out.text = kText;
    out.seconds = static_cast<double>(out.audio.size()) / 16000;
    return out;
  }();
  return s;
}

speech::Aligner& SharedAligner() {
  static auto a = speech::Aligner::Create();
  if (!a) {
    std::fprintf(stderr, "bench_align: %s\n", a.message().c_str());
    std::exit(1);
  }
  return **a;
}

void Run(benchmark::State& state, const std::vector<int16_t>& audio, const std::string& text, double seconds) {
  speech::Aligner& aligner = SharedAligner();
  for (auto _ : state) {
    auto a = text.empty() ? aligner.RecognizePhones(audio) : aligner.Align(audio, text);
    if (!a) {
      state.SkipWithError(a.message().c_str());
      return;
    }
    benchmark::DoNotOptimize(a->phones.data());
  }
  state.counters["audio_s"] = seconds;
  state.counters["rtf"] = benchmark::Counter(seconds * static_cast<double>(state.iterations()),
                                             benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_AlignFiveSeconds(benchmark::State& state) {
  const Speech& s = FiveSeconds();
  Run(state, s.audio, s.text, s.seconds);
}
BENCHMARK(BM_AlignFiveSeconds)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_AlignHumanSpeech(benchmark::State& state) {
  auto in = io::ReadAudio("/usr/share/sounds/alsa/Front_Center.wav");
  if (!in) {
    state.SkipWithError(in.message().c_str());
    return;
  }
  const auto audio = *speech::ToMono(*in);
  Run(state, audio, "front center", static_cast<double>(audio.size()) / 16000);
}
BENCHMARK(BM_AlignHumanSpeech)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_RecognizePhones(benchmark::State& state) {
  const Speech& s = FiveSeconds();
  Run(state, s.audio, "", s.seconds);
}
BENCHMARK(BM_RecognizePhones)->Unit(benchmark::kMillisecond)->UseRealTime();

int Long(double seconds) {
  const Speech& s = FiveSeconds();
  const size_t copies = static_cast<size_t>(std::ceil(seconds / (s.seconds + 0.5)));
  std::vector<int16_t> audio;
  std::string text;
  for (size_t i = 0; i < copies; ++i) {
    audio.insert(audio.end(), s.audio.begin(), s.audio.end());
    audio.resize(audio.size() + 8000, 0);  // half a second between
    text += s.text + " ";
  }
  speech::Aligner& aligner = SharedAligner();
  rusage before{};
  getrusage(RUSAGE_SELF, &before);
  const auto t0 = std::chrono::steady_clock::now();
  auto a = aligner.Align(audio, text);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!a) {
    std::fprintf(stderr, "bench_align: %s\n", a.message().c_str());
    return 1;
  }
  rusage after{};
  getrusage(RUSAGE_SELF, &after);
  const double audio_s = static_cast<double>(audio.size()) / 16000;
  std::printf("{\"audio_s\": %.1f, \"words\": %zu, \"phones\": %zu, \"align_s\": %.2f, \"rtf\": %.4f, "
              "\"cpu_s\": %.2f, \"max_rss_mb\": %.1f, \"rss_before_align_mb\": %.1f, \"audio_mb\": %.1f}\n",
              audio_s, a->words.size(), a->phones.size(), wall, wall / audio_s,
              (after.ru_utime.tv_sec - before.ru_utime.tv_sec) + (after.ru_utime.tv_usec - before.ru_utime.tv_usec) * 1e-6,
              after.ru_maxrss / 1024.0, before.ru_maxrss / 1024.0, audio.size() * 2 / 1e6);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 3 && std::strcmp(argv[1], "--long") == 0) return Long(std::atof(argv[2]));
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
