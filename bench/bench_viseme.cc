// The viseme topic's cost per registered 3D frame (docs/PERFORMANCE.md,
// "The viseme topic"): a frame of 20,162 reference vertices (the virtual
// rig's face at 0.5 mm, vertex step 2, BM_RegisterFrame) projected into a
// 50-component space on all of them, with 40 phone clusters. Random values:
// the cost does not depend on them.
//
// BM_ProjectFrame: model::VisemeProjector::Project, what articulad runs on
// the registration thread (shape gathered from the registration's floats,
// coordinates, nearest cluster), the space in the caches;
// BM_ProjectFrameColdCache: the same with the caches flushed before each
// frame, as the registration between frames does. BM_ProjectFrameMessage: that plus the
// VisemeFrame message filled and serialised as the daemon sends it (the
// send itself not included). BM_ProjectFrameFromBytes: the same numbers the
// way an offline tool gets them from a RegisteredFrame's bytes
// (ShapeVectorOf, model::Project, NearestCluster), for comparison.
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "articula/stream.pb.h"
#include "pipeline/model/viseme_projector.h"
#include "pipeline/model/viseme_space.h"

namespace articula::model {
namespace {

constexpr size_t kVertices = 20162;
constexpr int kComponents = 50;
constexpr int kClusters = 40;

struct Setup {
  VisemeSpace space;
  std::vector<float> shape;
  std::vector<uint8_t> valid;
};

const Setup& TheSetup() {
  static const Setup s = [] {
    Setup s;
    std::mt19937 rng(1);
    std::normal_distribution<float> noise(0, 1);
    std::uniform_real_distribution<double> u(0, 1);
    std::vector<float> ref(3 * kVertices);
    for (float& v : ref) v = 100 * noise(rng);
    s.space.reference.set_vertex_count(kVertices);
    s.space.reference.set_vertices(std::string(reinterpret_cast<const char*>(ref.data()), 4 * ref.size()));
    for (size_t i = 0; i < kVertices; ++i) s.space.vertices.push_back(static_cast<uint32_t>(i));
    const Eigen::Index d = 3 * static_cast<Eigen::Index>(kVertices);
    s.space.shape.mean = Eigen::Map<const Eigen::VectorXf>(ref.data(), d);
    s.space.shape.dual = Eigen::MatrixXf::NullaryExpr(kComponents, d, [&] { return 0.01f * noise(rng); });
    s.space.shape.components = s.space.shape.dual.transpose();
    s.space.shape.variance = Eigen::VectorXd::Constant(kComponents, 4.0);
    for (int c = 0; c < kClusters; ++c) {
      PhoneCluster cluster;
      char name[16];
      std::snprintf(name, sizeof name, "P%d", c);
      cluster.phone = name;
      cluster.core_mean = Eigen::VectorXd::NullaryExpr(kComponents, [&] { return 2.0 * noise(rng); });
      cluster.mean = cluster.core_mean;
      s.space.clusters.push_back(cluster);
      std::snprintf(name, sizeof name, "V%d", c % 12);
      s.space.cluster_visemes.push_back(name);
    }
    // A frame: the reference moved by up to a few mm, 2 % of vertices lost.
    s.shape = ref;
    for (float& v : s.shape) v += 2 * noise(rng);
    s.valid.assign(kVertices, 1);
    for (uint8_t& v : s.valid) v = u(rng) < 0.02 ? 0 : 1;
    return s;
  }();
  return s;
}

void BM_ProjectFrame(benchmark::State& state) {
  const Setup& s = TheSetup();
  auto projector = VisemeProjector::Create(s.space);
  if (!projector) return state.SkipWithError(projector.message().c_str());
  VisemeProjection out;
  for (auto _ : state) {
    if (Status e = projector->Project(s.shape.data(), s.valid.data(), kVertices, &out); !e)
      return state.SkipWithError(e.message().c_str());
    benchmark::DoNotOptimize(out.coordinates.data());
    benchmark::ClobberMemory();
  }
  state.counters["missing"] = out.missing_vertices;
}
BENCHMARK(BM_ProjectFrame)->Unit(benchmark::kMicrosecond);

// As in the daemon, where the registration between two frames (tens of MB
// of images and flow fields) pushes the space's 12 MB dual basis out of
// the caches: before each projection, untimed, a 128 MB buffer is
// written over.
void BM_ProjectFrameColdCache(benchmark::State& state) {
  const Setup& s = TheSetup();
  auto projector = VisemeProjector::Create(s.space);
  if (!projector) return state.SkipWithError(projector.message().c_str());
  VisemeProjection out;
  std::vector<uint64_t> evict(16 << 20);
  uint64_t round = 0;
  for (auto _ : state) {
    state.PauseTiming();
    ++round;
    for (uint64_t& v : evict) v += round;
    benchmark::ClobberMemory();
    state.ResumeTiming();
    if (Status e = projector->Project(s.shape.data(), s.valid.data(), kVertices, &out); !e)
      return state.SkipWithError(e.message().c_str());
    benchmark::DoNotOptimize(out.coordinates.data());
    benchmark::ClobberMemory();
  }
  benchmark::DoNotOptimize(evict.data());
}
BENCHMARK(BM_ProjectFrameColdCache)->Unit(benchmark::kMicrosecond);

void BM_ProjectFrameMessage(benchmark::State& state) {
  const Setup& s = TheSetup();
  auto projector = VisemeProjector::Create(s.space);
  if (!projector) return state.SkipWithError(projector.message().c_str());
  VisemeProjection out;
  proto::VisemeFrame m;
  std::string bytes;
  uint64_t index = 0;
  for (auto _ : state) {
    if (Status e = projector->Project(s.shape.data(), s.valid.data(), kVertices, &out); !e)
      return state.SkipWithError(e.message().c_str());
    // As daemon/output_stage.cc fills it.
    m.set_schema_version(1);
    m.set_frame_index(index++);
    m.mutable_coordinates()->Clear();
    m.mutable_coordinates()->Add(out.coordinates.data(), out.coordinates.data() + out.coordinates.size());
    m.set_nearest_phone(projector->phone(out.cluster));
    m.set_nearest_viseme(projector->viseme(out.cluster));
    m.set_distance(out.distance);
    m.set_missing_vertices(static_cast<uint32_t>(out.missing_vertices));
    m.set_shape_vertices(static_cast<uint32_t>(projector->shape_vertices()));
    m.SerializeToString(&bytes);
    benchmark::DoNotOptimize(bytes.data());
  }
  state.counters["bytes"] = static_cast<double>(bytes.size());
}
BENCHMARK(BM_ProjectFrameMessage)->Unit(benchmark::kMicrosecond);

void BM_ProjectFrameFromBytes(benchmark::State& state) {
  const Setup& s = TheSetup();
  const std::string shape(reinterpret_cast<const char*>(s.shape.data()), 4 * s.shape.size());
  const std::string valid(reinterpret_cast<const char*>(s.valid.data()), s.valid.size());
  Eigen::VectorXf x;
  for (auto _ : state) {
    ShapeVectorOf(s.space, shape, valid, &x);
    const Eigen::VectorXf a = Project(s.space.shape, x);
    const NearestPhone nearest = NearestCluster(s.space, a);
    benchmark::DoNotOptimize(a.data());
    benchmark::DoNotOptimize(nearest.distance);
  }
}
BENCHMARK(BM_ProjectFrameFromBytes)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace articula::model

BENCHMARK_MAIN();
