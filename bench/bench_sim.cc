// Virtual rig speed: one 640x480 camera frame of the head lit by a pattern
// (fast renderer, warm-started as in a session), and the per-frame head
// height map for a new articulation. Argument: TBB threads.
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include "pipeline/codec/codec_factory.h"
#include "pipeline/sim/analytic_scene.h"
#include "pipeline/sim/default_rig.h"
#include "pipeline/sim/head_renderer.h"
#include "pipeline/sim/rig_simulator.h"
#include "pipeline/speech/coarticulation.h"

namespace articula::sim {
namespace {

// The rig's calibration, its ps3+2 patterns and the head saying "ah".
struct FaceSetup {
  Calibration calib = DefaultRigCalibration();
  std::vector<cv::Mat1b> patterns;
  HeadFrameScene scene;
  FaceSetup() {
    codec::CodecOptions o;
    o.projector_size = calib.projector_size;
    patterns = (*codec::CreateCodec(o))->GeneratePatterns();
    HeadPose pose;
    pose.articulation = speech::PhoneTarget("aa");
    scene.head = FaceScene(pose).heads[0];
  }
};

void BM_HeadRenderFrame(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(0));
  FaceSetup face;
  const auto& patterns = face.patterns;
  HeadFrameScene& scene = face.scene;
  HeadRenderer renderer(face.calib, RenderOptions());
  cv::Mat1b image;
  uint64_t frame = 0;
  renderer.Render(scene, patterns[0], frame, &image);
  for (auto _ : state) {
    ++frame;
    // The head moves 0.05 mm per frame (10 mm/s), as in speech.
    scene.head.cam_from_head_translation_mm[0] = 0.05 * (frame % 100);
    renderer.Render(scene, patterns[frame % patterns.size()], frame, &image);
    benchmark::DoNotOptimize(image.data);
  }
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_HeadRenderFrame)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_HeadHeightMap(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(0));
  const HeadModel head;
  HeadPose pose;
  double jaw = 0;
  for (auto _ : state) {
    pose.articulation.jaw_open_mm = jaw = jaw > 15 ? 0 : jaw + 0.5;
    auto map = BuildHeightMap(head, pose);
    benchmark::DoNotOptimize(map.get());
  }
}
BENCHMARK(BM_HeadHeightMap)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// The incremental builder a session uses (static upper face copied).
void BM_HeadHeightMapBuilder(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(0));
  const HeadModel head;
  const HeightMapBuilder builder(head);
  HeadPose pose;
  double jaw = 0;
  for (auto _ : state) {
    pose.articulation.jaw_open_mm = jaw = jaw > 15 ? 0 : jaw + 0.5;
    pose.blink = jaw > 12 ? 0.5 : 0.0;
    auto map = builder.Build(pose);
    benchmark::DoNotOptimize(map.get());
  }
}
BENCHMARK(BM_HeadHeightMapBuilder)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// The rig's two per-frame pieces apart: the exact geometry of a reference
// instant (once per group; the head moving as between groups) and an
// interpolated in-between frame.
void BM_TraceGeometry(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(0));
  FaceSetup face;
  HeadFrameScene& scene = face.scene;
  HeadRenderer renderer(face.calib, RenderOptions());
  FrameGeometry g;
  uint64_t k = 0;
  for (auto _ : state) {
    scene.head.cam_from_head_translation_mm[0] = 0.17 * (k++ % 20);  // 6.6 mm/s over 25 ms
    renderer.TraceGeometry(scene, &g);
    benchmark::DoNotOptimize(g.shade.data);
  }
}
BENCHMARK(BM_TraceGeometry)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_RenderBetween(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(0));
  FaceSetup face;
  const auto& patterns = face.patterns;
  HeadFrameScene& scene = face.scene;
  HeadRenderer renderer(face.calib, RenderOptions());
  std::vector<PreparedPattern> prepared(patterns.begin(), patterns.end());
  FrameGeometry a, b;
  renderer.TraceGeometry(scene, &a);
  scene.head.cam_from_head_translation_mm[0] = 0.17;
  renderer.TraceGeometry(scene, &b);
  scene.head.cam_from_head_translation_mm[0] = 0.085;
  cv::Mat1b image;
  uint64_t k = 0;
  for (auto _ : state) {
    renderer.RenderBetween(a, b, 0.5, scene, prepared[k % 5], k, &image);
    ++k;
    benchmark::DoNotOptimize(image.data);
  }
}
BENCHMARK(BM_RenderBetween)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// The whole virtual rig per camera frame, as `articula simulate` runs it:
// Festival-timed speech (a fixed phone list here), blinks and sway, 40 Hz
// reference instants traced exactly and the frames between interpolated.
// Second argument 1: with the ground truth of every 3D frame.
void BM_RigSimulatorFrame(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(0));
  // 20 s of speech (a phrase repeated), so no run of the loop reaches its end.
  std::vector<speech::Phone> phones;
  const char* names[] = {"pau", "dh", "ax", "b", "er", "ch", "k", "ax", "n", "uw", "s", "l", "ih", "d", "aa", "n", "pau"};
  double t = 0;
  while (t < 20)
    for (const char* n : names) {
      phones.push_back({n, t, t + 0.09});
      t += 0.09;
    }
  const HeadScript head_script(speech::Coarticulation(phones, speech::CoarticulationOptions()), HeadMotionOptions(), 1);
  auto sim = RigSimulator::Create(RigSimulatorOptions(), &head_script);
  if (!sim) {
    state.SkipWithError(sim.message().c_str());
    return;
  }
  CameraFrame frame;
  const int n = (*sim)->pattern_count();
  // Steady state: the first groups start cold (no warm starts) and are not timed.
  uint64_t index = 0;
  for (; index < static_cast<uint64_t>(3 * n); ++index) (*sim)->RenderFrame(index, &frame);
  int64_t traced = 0;
  for (auto _ : state) {
    (*sim)->RenderFrame(index, &frame);
    if (state.range(1) && frame.pattern_index == n - 1) {
      GroupTruth truth;
      (*sim)->RenderTruth(index / n, &truth);
      benchmark::DoNotOptimize(truth.truth.truth.points_mm.data);
    }
    traced += (*sim)->traced_pixels();
    ++index;
    benchmark::DoNotOptimize(frame.image.data);
  }
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  // Pixels of in-between frames traced exactly (edges passing), per frame.
  state.counters["traced_px"] = static_cast<double>(traced) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_RigSimulatorFrame)->Args({1, 0})->Args({2, 0})->Args({2, 1})->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace articula::sim

BENCHMARK_MAIN();
