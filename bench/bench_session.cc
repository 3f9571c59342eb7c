// Whole-session reconstruction throughput: read a recorded session (MCAP,
// lz4 chunks, protobuf), assemble pattern groups, decode and triangulate
// every 3D frame, as `articula reconstruct SESSION` does minus file output.
// Reports 3D frames per second; the argument is the number of TBB threads.
#include <filesystem>

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include "pipeline/reconstruct/session_reconstruction.h"
#include "pipeline/codec/codec_factory.h"
#include "pipeline/io/session.h"
#include "pipeline/sim/analytic_scene.h"
#include "pipeline/sim/default_rig.h"
#include "pipeline/sim/pattern_renderer.h"

namespace articula {

// 100 ps3+2 groups (500 frames, 2.5 s at 200 Hz) of the demo scene: two
// rendered noise realisations alternated, so the codec sees real noise.
const std::string& SessionPath() {
  static const std::string path = [] {
    const std::string p = (std::filesystem::temp_directory_path() / "articula_bench_session.mcap").string();
    io::RigDescription rig;
    rig.rig_id = "bench";
    rig.calibration = sim::DefaultRigCalibration();
    rig.codec.projector_size = rig.calibration.projector_size;
    auto codec = codec::CreateCodec(rig.codec);
    const auto patterns = (*codec)->GeneratePatterns();
    std::vector<sim::RenderedGroup> groups;
    for (uint64_t seed : {1, 2}) {
      sim::RenderOptions o;
      o.seed = seed;
      groups.push_back(sim::RenderPatterns(sim::DemoScene(), rig.calibration, patterns, o));
    }
    auto w = io::SessionWriter::Create(p, rig);
    for (uint64_t seq = 0; seq < 500; ++seq) {
      CameraFrame f;
      f.image = groups[(seq / 5) % 2].frames[seq % 5];
      f.sequence = seq;
      f.sensor_time_ns = static_cast<int64_t>(seq) * 5000000;
      f.pattern_index = static_cast<int>(seq % 5);
      (void)(*w)->WriteFrame(f);
    }
    (void)(*w)->Close();
    return p;
  }();
  return path;
}

namespace {

void BM_Session_Reconstruct(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(0));
  reconstruct::SessionJob job;
  job.session = SessionPath();
  job.output_dir = (std::filesystem::temp_directory_path() / "articula_bench_session_out").string();
  job.formats.clear();
  uint64_t frames = 0;
  for (auto _ : state) {
    auto summary = reconstruct::ReconstructSession(job);
    if (!summary) {
      state.SkipWithError(summary.message().c_str());
      return;
    }
    frames += summary->reconstructed;
  }
  state.counters["frames_3d_per_s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
  state.counters["file_MB"] = std::filesystem::file_size(SessionPath()) / 1e6;
}
BENCHMARK(BM_Session_Reconstruct)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace articula

int main(int argc, char** argv) {
  articula::SessionPath();  // write the session before timing
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
