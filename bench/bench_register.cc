// Registration speed, per 3D frame (40 Hz; budget 20 ms on 2 cores for the
// whole registration). Argument: TBB threads (OpenCV's loops run on TBB too).
//
// BM_Flow: optical flow on a 320x400 cylindrical map pair (0.5 mm cells),
// synthetic: skin-like sinusoidal texture, markers, a smooth radius surface,
// the jaw moved by up to 12 cells. Second argument 0: cold start; 1: warm
// start from the previous frame's flow.
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include "pipeline/codec/codec_factory.h"
#include "pipeline/register/optical_flow.h"
#include "pipeline/register/registration.h"
#include "pipeline/sim/head_script.h"
#include "pipeline/sim/rig_simulator.h"
#include "pipeline/triangulate/triangulator.h"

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

// BM_RegisterFrame: the whole registration of one 640x480 3D frame (marker
// tracking, pose, teeth and tongue removal, hole filling, the cylinder map,
// flow, sampling) of the virtual rig's speaking head, frames of a 1 s
// sequence in order against its first. Decoding is not included (it is the
// daemon's other stage). Counters: the mean of each step, ms.
struct Sequence {
  std::vector<DepthField> frames;
  cv::Matx33d camera_matrix;
};

const Sequence& SpeakingHead() {
  static const Sequence seq = [] {
    Sequence s;
    std::vector<speech::Phone> phones;
    const std::pair<const char*, double> ends[] = {{"pau", 0.1}, {"b", 0.2}, {"aa", 0.45}, {"m", 0.55},
                                                   {"ae", 0.8},  {"s", 0.9}, {"pau", 1.2}};
    double t = 0;
    for (const auto& [name, end] : ends) {
      phones.push_back({name, t, end});
      t = end;
    }
    static const sim::HeadScript head_script(speech::Coarticulation(phones, speech::CoarticulationOptions()),
                                             sim::HeadMotionOptions(), 11);
    auto rig = sim::RigSimulator::Create(sim::RigSimulatorOptions(), &head_script);
    if (!rig) return s;
    auto codec = codec::CreateCodec((*rig)->codec());
    auto tri = Triangulator::Create((*rig)->calibration());
    if (!codec || !tri) return s;
    s.camera_matrix = (*rig)->calibration().camera_matrix;
    const int n = (*rig)->pattern_count();
    for (int g = 0; g <= 40; ++g) {
      std::vector<cv::Mat> images;
      for (int j = 0; j < n; ++j) {
        CameraFrame f;
        (*rig)->RenderFrame(static_cast<uint64_t>(g * n + j), &f);
        images.push_back(f.image.clone());
      }
      codec::DecodedGroup decoded;
      DepthField d;
      if (!(*codec)->Decode(images, &decoded) || !tri->Triangulate(&decoded, &d)) return Sequence();
      s.frames.push_back({d.points_mm.clone(), d.texture.clone(), d.valid.clone(), cv::Mat1f(), cv::Mat1f()});
    }
    return s;
  }();
  return seq;
}

void BM_RegisterFrame(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(0));
  const Sequence& seq = SpeakingHead();
  if (seq.frames.size() < 2) {
    state.SkipWithError("the virtual rig did not render");
    return;
  }
  const RegistrationOptions options;
  auto ref = MakeReference(seq.frames[0], seq.camera_matrix, options);
  if (!ref) {
    state.SkipWithError(ref.message().c_str());
    return;
  }
  std::unique_ptr<Registrar> registrar;
  FrameRegistration out;
  StepTimes sum;
  size_t next = 1;
  int64_t frames = 0;
  for (auto _ : state) {
    if (!registrar || next == seq.frames.size()) {
      state.PauseTiming();
      registrar = std::make_unique<Registrar>(*ref, options, ReferenceMarkers(*ref));
      next = 1;
      state.ResumeTiming();
    }
    const Status s = registrar->Register(seq.frames[next++], &out);
    if (!s.ok()) {
      state.SkipWithError(s.message().c_str());
      return;
    }
    const StepTimes& t = out.times;
    sum = {sum.track_ms + t.track_ms, sum.rigid_ms + t.rigid_ms, sum.preprocess_ms + t.preprocess_ms,
           sum.map_ms + t.map_ms, sum.flow_ms + t.flow_ms, sum.sample_ms + t.sample_ms};
    ++frames;
  }
  const double n = static_cast<double>(std::max<int64_t>(1, frames));
  state.counters["track_ms"] = sum.track_ms / n;
  state.counters["pose_ms"] = sum.rigid_ms / n;
  state.counters["preprocess_ms"] = sum.preprocess_ms / n;
  state.counters["map_ms"] = sum.map_ms / n;
  state.counters["flow_ms"] = sum.flow_ms / n;
  state.counters["sample_ms"] = sum.sample_ms / n;
  state.counters["vertices"] = static_cast<double>(ref->vertex_cells.size());
}
BENCHMARK(BM_RegisterFrame)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();


// The steps of BM_RegisterFrame on their own (cylinder map, preprocess,
// marker tracking), on the same sequence's registered frames, and the whole
// registration's process CPU. Counter cpu_ms: the process's CPU time
// (getrusage: all threads, TBB's workers included) per iteration, which the
// CPU column (the main thread only) does not show.
double ProcessCpuMs() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return 1e3 * (static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
                1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec));
}

// Each frame of the sequence with its registration (pose, mouth rectangle,
// the preprocessed field, the markers), once.
struct RegisteredSequence {
  std::unique_ptr<ReferenceFace> reference;
  std::vector<FrameRegistration> frames;  // frames[i] registers SpeakingHead().frames[i + 1]
};

const RegisteredSequence& SpeakingHeadRegistered() {
  static const RegisteredSequence rs = [] {
    RegisteredSequence r;
    const Sequence& seq = SpeakingHead();
    if (seq.frames.size() < 2) return r;
    auto ref = MakeReference(seq.frames[0], seq.camera_matrix, RegistrationOptions());
    if (!ref) return r;
    r.reference = std::make_unique<ReferenceFace>(std::move(*ref));
    Registrar registrar(*r.reference, RegistrationOptions(), ReferenceMarkers(*r.reference));
    for (size_t i = 1; i < seq.frames.size(); ++i) {
      FrameRegistration out;
      if (!registrar.Register(seq.frames[i], &out).ok()) return RegisteredSequence();
      r.frames.push_back(std::move(out));
    }
    return r;
  }();
  return rs;
}

void BM_MapToCylinder(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(0));
  const RegisteredSequence& rs = SpeakingHeadRegistered();
  if (rs.frames.empty()) {
    state.SkipWithError("the virtual rig's sequence did not register");
    return;
  }
  const CylinderMapOptions options;
  CylinderImage image;
  size_t next = 0;
  const double cpu0 = ProcessCpuMs();
  for (auto _ : state) {
    const FrameRegistration& f = rs.frames[next++ % rs.frames.size()];
    const reg::RigidPose reference_from_frame = reg::Inverse(f.frame_from_reference);
    MapToCylinder(f.depth, reference_from_frame, rs.reference->grid, options, &image);
    benchmark::DoNotOptimize(image.radius.data);
  }
  state.counters["cpu_ms"] = (ProcessCpuMs() - cpu0) / static_cast<double>(std::max<int64_t>(1, state.iterations()));
}
BENCHMARK(BM_MapToCylinder)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();

// The rest of BM_RegisterFrame's map step: the two-channel flow image of a
// frame's cylinder map (registration.cc).
void BM_FlowImage(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(0));
  const RegisteredSequence& rs = SpeakingHeadRegistered();
  if (rs.frames.empty()) {
    state.SkipWithError("the virtual rig's sequence did not register");
    return;
  }
  const RegistrationOptions options;
  cv::Mat2f out;
  size_t next = 0;
  const double cpu0 = ProcessCpuMs();
  for (auto _ : state) {
    FlowImage(rs.frames[next++ % rs.frames.size()].image, options.radius_weight, options.shading_sigma_cells, &out);
    benchmark::DoNotOptimize(out.data);
  }
  state.counters["cpu_ms"] = (ProcessCpuMs() - cpu0) / static_cast<double>(std::max<int64_t>(1, state.iterations()));
}
BENCHMARK(BM_FlowImage)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();

// Teeth and tongue removal and hole filling of a raw frame (copied into
// place outside the timing). Counters: each part, ms.
void BM_Preprocess(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(0));
  const RegisteredSequence& rs = SpeakingHeadRegistered();
  const Sequence& seq = SpeakingHead();
  if (rs.frames.empty()) {
    state.SkipWithError("the virtual rig's sequence did not register");
    return;
  }
  const RegistrationOptions options;
  DepthField d;
  preprocess::MouthInteriorResult mouth;
  preprocess::HoleFillResult fill;
  size_t next = 0;
  double mouth_ms = 0, fill_ms = 0, cpu = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const size_t i = next++ % rs.frames.size();
    seq.frames[i + 1].points_mm.copyTo(d.points_mm);
    seq.frames[i + 1].texture.copyTo(d.texture);
    seq.frames[i + 1].valid.copyTo(d.valid);
    const double c0 = ProcessCpuMs();
    state.ResumeTiming();
    const auto t0 = std::chrono::steady_clock::now();
    Status s = preprocess::RemoveMouthInterior(rs.frames[i].mouth_rect, options.mouth, &d, &mouth);
    const auto t1 = std::chrono::steady_clock::now();
    if (s.ok()) s = preprocess::FillHoles(rs.reference->camera_matrix, options.fill, &d, &fill);
    const auto t2 = std::chrono::steady_clock::now();
    state.PauseTiming();
    cpu += ProcessCpuMs() - c0;
    state.ResumeTiming();
    if (!s.ok()) {
      state.SkipWithError(s.message().c_str());
      return;
    }
    mouth_ms += std::chrono::duration<double, std::milli>(t1 - t0).count();
    fill_ms += std::chrono::duration<double, std::milli>(t2 - t1).count();
  }
  const double n = static_cast<double>(std::max<int64_t>(1, state.iterations()));
  state.counters["mouth_ms"] = mouth_ms / n;
  state.counters["fill_ms"] = fill_ms / n;
  state.counters["cpu_ms"] = cpu / n;
}
BENCHMARK(BM_Preprocess)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_TrackMarkers(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(0));
  const RegisteredSequence& rs = SpeakingHeadRegistered();
  const Sequence& seq = SpeakingHead();
  if (rs.frames.empty()) {
    state.SkipWithError("the virtual rig's sequence did not register");
    return;
  }
  const ReferenceFace& ref = *rs.reference;
  std::vector<cv::Point2d> source, predicted;
  for (const auto& m : ref.markers) source.push_back(m.pixel);
  const MarkerTrackOptions options;
  size_t next = 0;
  const double cpu0 = ProcessCpuMs();
  for (auto _ : state) {
    const size_t i = next++ % rs.frames.size();
    const std::vector<TrackedMarker>& previous = i == 0 ? ReferenceMarkers(ref) : rs.frames[i - 1].markers;
    predicted.assign(source.size(), cv::Point2d(NAN, NAN));
    for (size_t j = 0; j < source.size(); ++j)
      if (previous[j].found) predicted[j] = previous[j].pixel;
    auto tracked = TrackMarkersFrom(ref.marker_texture, source, seq.frames[i + 1].texture, predicted, options,
                                    &seq.frames[i + 1].valid, &ref.marker_mask);
    benchmark::DoNotOptimize(tracked.data());
  }
  state.counters["cpu_ms"] = (ProcessCpuMs() - cpu0) / static_cast<double>(std::max<int64_t>(1, state.iterations()));
}
BENCHMARK(BM_TrackMarkers)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();

// BM_RegisterFrame's loop with the process's CPU time per frame.
void BM_RegisterFrameCpu(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(0));
  const RegisteredSequence& rs = SpeakingHeadRegistered();
  const Sequence& seq = SpeakingHead();
  if (rs.frames.empty()) {
    state.SkipWithError("the virtual rig's sequence did not register");
    return;
  }
  const RegistrationOptions options;
  std::unique_ptr<Registrar> registrar;
  FrameRegistration out;
  size_t next = 1;
  double cpu = 0;
  for (auto _ : state) {
    if (!registrar || next == seq.frames.size()) {
      state.PauseTiming();
      registrar = std::make_unique<Registrar>(*rs.reference, options, ReferenceMarkers(*rs.reference));
      next = 1;
      state.ResumeTiming();
    }
    const double c0 = ProcessCpuMs();
    const Status s = registrar->Register(seq.frames[next++], &out);
    cpu += ProcessCpuMs() - c0;
    if (!s.ok()) {
      state.SkipWithError(s.message().c_str());
      return;
    }
  }
  state.counters["cpu_ms"] = cpu / static_cast<double>(std::max<int64_t>(1, state.iterations()));
}
BENCHMARK(BM_RegisterFrameCpu)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();
}  // namespace
}  // namespace articula::reg

BENCHMARK_MAIN();
