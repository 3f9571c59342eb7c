// Reconstruction speed: decode + triangulate + mesh of one 640x480 ps3+2 group
// of the virtual rig (the live path), its stages separately, and decode +
// triangulate of SLStudio's 1688x1352 skull_2x3 set. The argument is the
// number of TBB threads (1 = one core). Results go to docs/PERFORMANCE.md.
#include <filesystem>
#include <vector>

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include "pipeline/codec/codec_factory.h"
#include "pipeline/io/calibration_io.h"
#include "pipeline/io/image_io.h"
#include "pipeline/mesh/grid_mesh.h"
#include "pipeline/sim/analytic_scene.h"
#include "pipeline/sim/default_rig.h"
#include "pipeline/sim/pattern_renderer.h"
#include "pipeline/triangulate/triangulator.h"

namespace articula {
namespace {

struct RigGroup {
  Calibration calibration = sim::DefaultRigCalibration();
  std::unique_ptr<codec::Codec> codec;
  std::vector<cv::Mat> frames;
  RigGroup() {
    codec::CodecOptions o;
    o.projector_size = calibration.projector_size;
    codec = std::move(*codec::CreateCodec(o));
    auto g = sim::RenderPatterns(sim::DemoScene(), calibration, codec->GeneratePatterns(), sim::RenderOptions());
    frames.assign(g.frames.begin(), g.frames.end());
  }
};

}  // namespace

const RigGroup& Group() {
  static const RigGroup g;
  return g;
}

namespace {

void BM_Rig640_DecodeTriangulateMesh(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(0));
  const RigGroup& g = Group();
  auto tri = *Triangulator::Create(g.calibration);
  codec::DecodedGroup decoded;
  DepthField depth;
  Mesh mesh;
  for (auto _ : state) {
    (void)g.codec->Decode(g.frames, &decoded);
    (void)tri.Triangulate(&decoded, &depth);
    mesh::BuildGridMesh(depth, mesh::GridMeshOptions(), &mesh);
    benchmark::DoNotOptimize(mesh.faces.data());
  }
  state.counters["valid_points"] = depth.CountValid();
  state.counters["faces"] = static_cast<double>(mesh.FaceCount());
  state.counters["groups_per_s"] = benchmark::Counter(state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Rig640_DecodeTriangulateMesh)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Rig640_Decode(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(0));
  const RigGroup& g = Group();
  codec::DecodedGroup decoded;
  for (auto _ : state) {
    (void)g.codec->Decode(g.frames, &decoded);
    benchmark::DoNotOptimize(decoded.column.data);
  }
}
BENCHMARK(BM_Rig640_Decode)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Rig640_Triangulate(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(0));
  const RigGroup& g = Group();
  auto tri = *Triangulator::Create(g.calibration);
  codec::DecodedGroup pristine, decoded;
  (void)g.codec->Decode(g.frames, &pristine);
  DepthField depth;
  for (auto _ : state) {
    state.PauseTiming();  // Triangulate consumes its input: restore it untimed
    pristine.column.copyTo(decoded.column);
    pristine.mask.copyTo(decoded.mask);
    pristine.texture.copyTo(decoded.texture);
    pristine.quality.copyTo(decoded.quality);
    state.ResumeTiming();
    (void)tri.Triangulate(&decoded, &depth);
    benchmark::DoNotOptimize(depth.points_mm.data);
  }
}
BENCHMARK(BM_Rig640_Triangulate)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Rig640_Mesh(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(0));
  const RigGroup& g = Group();
  auto tri = *Triangulator::Create(g.calibration);
  codec::DecodedGroup decoded;
  (void)g.codec->Decode(g.frames, &decoded);
  DepthField depth;
  (void)tri.Triangulate(&decoded, &depth);
  Mesh mesh;
  for (auto _ : state) {
    mesh::BuildGridMesh(depth, mesh::GridMeshOptions(), &mesh);
    benchmark::DoNotOptimize(mesh.faces.data());
  }
}
BENCHMARK(BM_Rig640_Mesh)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Skull2x3_DecodeTriangulate(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(0));
  const std::filesystem::path dir = std::filesystem::path(ARTICULA_SHARED_DIR) / "data" / "slstudio";
  auto calib = io::ReadCalibration((dir / "calibration.xml").string());
  if (!calib) {
    state.SkipWithError(("shared SLStudio data not found: " + calib.message()).c_str());
    return;
  }
  std::vector<cv::Mat> frames;
  for (int i = 0; i < 6; ++i) frames.push_back(*io::ReadGreyImage((dir / "skull_2x3" / ("frameSeq_0" + std::to_string(i) + ".png")).string()));
  codec::CodecOptions o;
  o.name = "ps2x3";
  o.projector_size = calib->projector_size;
  auto codec = std::move(*codec::CreateCodec(o));
  auto tri = *Triangulator::Create(*calib);
  codec::DecodedGroup decoded;
  DepthField depth;
  for (auto _ : state) {
    (void)codec->Decode(frames, &decoded);
    (void)tri.Triangulate(&decoded, &depth);
    benchmark::DoNotOptimize(depth.points_mm.data);
  }
  state.counters["valid_points"] = depth.CountValid();
}
BENCHMARK(BM_Skull2x3_DecodeTriangulate)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace articula

int main(int argc, char** argv) {
  articula::Group();  // render the virtual rig's group before any timing
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
