// Synthesis speed (docs/PERFORMANCE.md): 10 s of speech to a path and a
// .glb, on a viseme space of the virtual rig's size (12,355 shape vertices,
// 50 components, 40 phone clusters and 1,500 training frames at 40 Hz
// (37.5 s), made up here).
//
//   BM_TrajectorySolve: the trajectory of 1,000 slots (10 s), 50 components.
//   BM_DominancePath: the dominance path of the same.
//   BM_LearnDominance: the dominance model learned from the training
//     frames (once per space, when it is loaded).
//   BM_PaperPath: the paper's path of the same.
//   BM_AnimateTenSeconds: Festival's 10 s of speech (rendered once,
//     not timed) aligned with its text, the default (dominance) path at
//     25 fps and the .glb written: what `articula animate` does after
//     reading the space and learning its model.
#include <filesystem>
#include <random>

#include <benchmark/benchmark.h>

#include "pipeline/model/space_gltf.h"
#include "pipeline/speech/aligner.h"
#include "pipeline/speech/festival.h"
#include "pipeline/speech/resample.h"
#include "pipeline/synth/animation.h"
#include "pipeline/synth/paper_path.h"

namespace {

using namespace articula;

constexpr const char* kText =
    "The birch canoe slid on the smooth planks. Glue the sheet to the dark blue background. "
    "It's easy to tell the depth of a well. These days a chicken leg is a rare dish.";

const model::VisemeSpace& Space() {
  static const model::VisemeSpace space = [] {
    model::VisemeSpace s;
    std::mt19937 rng(3);
    std::normal_distribution<float> g;
    const int m = 12355, k = 50, side = 111;
    for (int i = 0; i < m; ++i) s.vertices.push_back(static_cast<uint32_t>(i));
    for (int r = 0; r + 1 < m / side; ++r)
      for (int c = 0; c + 1 < side; ++c) {
        const uint32_t a = static_cast<uint32_t>(r * side + c);
        for (uint32_t v : {a, a + side, a + 1, a + 1, a + side, a + side + 1}) s.faces.push_back(v);
      }
    s.shape.mean = Eigen::VectorXf(3 * m);
    for (int i = 0; i < m; ++i) s.shape.mean.segment<3>(3 * i) << static_cast<float>(i % side), static_cast<float>(i / side), 500;
    s.shape.components = Eigen::MatrixXf(3 * m, k);
    for (Eigen::Index i = 0; i < s.shape.components.size(); ++i) s.shape.components.data()[i] = 0.01f * g(rng);
    s.shape.dual = s.shape.components.transpose();
    s.shape.variance = Eigen::VectorXd(k);
    for (int j = 0; j < k; ++j) s.shape.variance[j] = 100.0 / (1 + j);
    const char* phones[] = {"AA", "AE", "AH", "AO", "AW", "AY", "B",  "CH", "D",  "DH", "EH", "ER", "EY", "F",
                            "G",  "HH", "IH", "IY", "JH", "K",  "L",  "M",  "N",  "NG", "OW", "OY", "P",  "R",
                            "S",  "SH", "T",  "TH", "UH", "UW", "V",  "W",  "Y",  "Z",  "ZH", "SIL"};
    for (const char* p : phones) {
      model::PhoneCluster c;
      c.phone = p;
      c.mean = Eigen::VectorXd(k);
      c.core_mean = Eigen::VectorXd(k);
      for (int j = 0; j < k; ++j) {
        c.mean[j] = std::sqrt(s.shape.variance[j]) * g(rng);
        c.core_mean[j] = c.mean[j];
      }
      c.covariance = Eigen::MatrixXd::Identity(k, k) * 0.3;
      s.clusters.push_back(c);
    }
    // Training frames: phones of 2-5 frames, each frame its cluster's mean plus noise.
    for (int f = 0, occurrence = 0; f < 1500; ++occurrence) {
      const size_t c = rng() % s.clusters.size();
      for (int n = 2 + static_cast<int>(rng() % 4); n > 0 && f < 1500; --n, ++f) {
        model::SpaceFrame frame;
        frame.time_ns = static_cast<int64_t>(f) * 25000000;
        frame.phone = s.clusters[c].phone;
        frame.occurrence = static_cast<uint32_t>(occurrence);
        frame.coordinates = s.clusters[c].mean.cast<float>();
        for (int j = 0; j < k; ++j) frame.coordinates[j] += 0.5f * g(rng);
        s.frames.push_back(frame);
      }
    }
    return s;
  }();
  return space;
}

speech::Alignment TenSecondsOfPhones() {
  speech::Alignment a;
  std::mt19937 rng(5);
  const auto& clusters = Space().clusters;
  double t = 0;
  while (t < 10) {
    const double d = 0.04 + 0.01 * static_cast<double>(rng() % 10);
    a.phones.push_back({clusters[rng() % clusters.size()].phone, t, t + d, -1});
    t += d;
  }
  a.duration_s = t;
  return a;
}

void BM_TrajectorySolve(benchmark::State& state) {
  const auto slots = synth::SlotsOf(TenSecondsOfPhones());
  for (auto _ : state) {
    auto path = synth::TrajectorySlots(Space(), slots);
    benchmark::DoNotOptimize(path);
  }
  state.counters["slots"] = static_cast<double>(slots.size());
}
BENCHMARK(BM_TrajectorySolve)->Unit(benchmark::kMillisecond);

const synth::MethodModels& Dominance() {
  static const synth::MethodModels models = *synth::PrepareMethod(Space(), synth::Method::kDominance);
  return models;
}

void BM_LearnDominance(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(synth::LearnDominance(Space()));
  state.counters["frames"] = static_cast<double>(Space().frames.size());
}
BENCHMARK(BM_LearnDominance)->Unit(benchmark::kMillisecond);

void BM_DominancePath(benchmark::State& state) {
  const auto slots = synth::SlotsOf(TenSecondsOfPhones());
  for (auto _ : state) benchmark::DoNotOptimize(synth::DominancePath(Space(), *Dominance().dominance, slots, 25));
  state.counters["slots"] = static_cast<double>(slots.size());
}
BENCHMARK(BM_DominancePath)->Unit(benchmark::kMillisecond);

void BM_PaperPath(benchmark::State& state) {
  const auto slots = synth::SlotsOf(TenSecondsOfPhones());
  for (auto _ : state) benchmark::DoNotOptimize(synth::PaperPath(Space(), slots, 25));
}
BENCHMARK(BM_PaperPath)->Unit(benchmark::kMillisecond);

void BM_AnimateTenSeconds(benchmark::State& state) {
  static const auto audio = [] {
    auto u = speech::Synthesize(kText);
    return u ? *speech::ToMono(u->audio) : std::vector<int16_t>();
  }();
  if (audio.empty()) {
    state.SkipWithError("festival failed");
    return;
  }
  auto aligner = speech::Aligner::Create();
  const synth::MethodModels& models = Dominance();
  const std::string out = (std::filesystem::temp_directory_path() / "articula_bench_animate.glb").string();
  for (auto _ : state) {
    auto alignment = (*aligner)->Align(audio, kText);
    auto path = synth::AnimatePath(Space(), *alignment, synth::Method::kDominance, 25, models);
    const Status s = model::WriteAnimatedGltf(Space(), *path, 25, out);
    if (!s) state.SkipWithError(s.message().c_str());
  }
  state.counters["audio_s"] = static_cast<double>(audio.size()) / speech::kRecognitionRateHz;
  std::filesystem::remove(out);
}
BENCHMARK(BM_AnimateTenSeconds)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
