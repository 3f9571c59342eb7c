// Virtual rig speed: one 640x480 camera frame of the head lit by a pattern
// (fast renderer, warm-started as in a session), and the per-frame head
// height map for a new articulation. Argument: TBB threads.
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include "pipeline/codec/codec_factory.h"
#include "pipeline/sim/analytic_scene.h"
#include "pipeline/sim/default_rig.h"
#include "pipeline/sim/head_renderer.h"
#include "pipeline/speech/coarticulation.h"

namespace articula::sim {
namespace {

void BM_HeadRenderFrame(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(0));
  const Calibration calib = DefaultRigCalibration();
  codec::CodecOptions o;
  o.projector_size = calib.projector_size;
  const auto patterns = (*codec::CreateCodec(o))->GeneratePatterns();
  HeadPose pose;
  pose.articulation = speech::PhoneTarget("aa");
  HeadFrameScene scene;
  scene.head = FaceScene(pose).heads[0];
  HeadRenderer renderer(calib, RenderOptions());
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

}  // namespace
}  // namespace articula::sim

BENCHMARK_MAIN();
