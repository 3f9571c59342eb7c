// Registration speed, per 3D frame (40 Hz; budget 20 ms on 2 cores for the
// whole registration). Argument: TBB threads (OpenCV's loops run on TBB too).
//
// BM_Flow: optical flow on a 320x400 cylindrical map pair (0.5 mm cells),
// synthetic: skin-like sinusoidal texture, markers, a smooth radius surface,
// the jaw moved by up to 12 cells. Second argument 0: cold start; 1: warm
// start from the previous frame's flow (the normal case).
#include <cmath>
#include <random>

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include "pipeline/register/optical_flow.h"

namespace articula::reg {
namespace {

// Two-channel face map inputs: (weighted radius, grey) and validity.
struct MapPair {
  cv::Mat2f reference, frame;
  cv::Mat1b reference_valid, frame_valid;
};

cv::Vec2f FaceMapCell(double x, double y) {
  const auto bump = [&](double cx, double cy, double s, double a) {
    return a * std::exp(-((x - cx) * (x - cx) + (y - cy) * (y - cy)) / (2 * s * s));
  };
  const double r = 80 - 0.0004 * (x - 160) * (x - 160) + bump(160, 200, 22, 18) + bump(160, 370, 28, 8);
  double g = 120 + 16 * std::sin(2 * M_PI * (0.8 * x + 0.6 * y) / 6) + 12 * std::sin(2 * M_PI * (-0.5 * x + 0.866 * y) / 7);
  for (int j = 0; j < 14; ++j)
    for (int i = 0; i < 11; ++i) {
      const double mx = 15 + 30 * i, my = 15 + 30 * j;
      g += 80 * std::exp(-((x - mx) * (x - mx) + (y - my) * (y - my)) / 4.5);
    }
  return cv::Vec2f(static_cast<float>(4 * r), static_cast<float>(g));
}

// The frame shows the reference moved by up to (3, 12) * jaw cells at the jaw.
MapPair MakeMapPair(double jaw) {
  constexpr int kCols = 320, kRows = 400;
  MapPair p;
  p.reference.create(kRows, kCols);
  p.frame.create(kRows, kCols);
  p.reference_valid = cv::Mat1b(kRows, kCols, uint8_t{255});
  p.frame_valid = cv::Mat1b(kRows, kCols, uint8_t{255});
  std::mt19937 rng(1);
  std::normal_distribution<float> noise(0.f, 2.f);
  for (int y = 0; y < kRows; ++y)
    for (int x = 0; x < kCols; ++x) {
      const double k = jaw * std::exp(-((x - 160.0) * (x - 160.0) + (y - 320.0) * (y - 320.0)) / (2 * 45.0 * 45.0));
      p.reference(y, x) = FaceMapCell(x, y) + cv::Vec2f(noise(rng), noise(rng));
      p.frame(y, x) = FaceMapCell(x - 3 * k, y - 12 * k) + cv::Vec2f(noise(rng), noise(rng));
    }
  return p;
}

void BM_Flow(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(0));
  const bool warm = state.range(1) != 0;
  const FlowOptions options;
  // The previous frame (jaw 80 % as far, 2.4 cells less at most) gives the warm start.
  const MapPair previous = MakeMapPair(0.8), current = MakeMapPair(1.0);
  FlowResult previous_flow, result;
  if (!ComputeFlow(previous.reference, previous.reference_valid, previous.frame, previous.frame_valid, nullptr,
                   options, &previous_flow)
           .ok()) {
    state.SkipWithError("flow failed");
    return;
  }
  for (auto _ : state) {
    const Status s = ComputeFlow(current.reference, current.reference_valid, current.frame, current.frame_valid,
                                 warm ? &previous_flow.flow : nullptr, options, &result);
    benchmark::DoNotOptimize(result.flow.data);
    if (!s.ok()) state.SkipWithError(s.message().c_str());
  }
  state.counters["confident"] = result.confident_cells;
}
BENCHMARK(BM_Flow)->ArgsProduct({{1, 2}, {0, 1}})->ArgNames({"threads", "warm"})->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace articula::reg

BENCHMARK_MAIN();
