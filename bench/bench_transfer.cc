// Articulation transfer's speed (docs/PERFORMANCE.md): the proof's viseme
// space (build/fixtures/viseme_corpus/space.mcap, made by ctest's fixture;
// another with ARTICULA_SPACE=PATH) moved onto person B's neutral face
// sampled every 0.9 mm (about 25,000 vertices), in metres, y up, facing +z.
// Peak memory is the process's (getrusage), printed as a counter.
#include <sys/resource.h>

#include <cstdlib>
#include <filesystem>

#include <benchmark/benchmark.h>

#include "pipeline/model/viseme_space_file.h"
#include "pipeline/sim/neutral_mesh.h"
#include "pipeline/transfer/articulation_transfer.h"

namespace {

using namespace articula;

void BM_TransferOntoATwentyFiveThousandVertexFace(benchmark::State& state) {
  const char* env = std::getenv("ARTICULA_SPACE");
  const std::string path = env ? env : "build/fixtures/viseme_corpus/space.mcap";
  if (!std::filesystem::exists(path)) {
    state.SkipWithError(("no viseme space at " + path + " (run ctest's fixture viseme_corpus, or set ARTICULA_SPACE)").c_str());
    return;
  }
  auto space = model::ReadVisemeSpace(path);
  if (!space) {
    state.SkipWithError(space.message().c_str());
    return;
  }
  const sim::Identity b = sim::Identity::PersonB();
  sim::NeutralMeshOptions o;
  o.spacing_mm = 0.9;
  auto face = sim::MakeNeutralMesh(sim::HeadModel(b), o);
  Mesh target = face->mesh;
  for (Eigen::Vector3f& v : target.vertices_mm) v = sim::HeadToTemplate(v);
  const transfer::TransferOptions options;
  for (auto _ : state) {
    auto r = transfer::TransferSpace(*space, target, "B.ply", options);
    if (!r) state.SkipWithError(r.message().c_str());
    benchmark::DoNotOptimize(r);
  }
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  state.counters["target_vertices"] = static_cast<double>(target.vertices_mm.size());
  state.counters["source_vertices"] = static_cast<double>(space->vertices.size());
  state.counters["peak_rss_mb"] = static_cast<double>(u.ru_maxrss) / 1024;
}
BENCHMARK(BM_TransferOntoATwentyFiveThousandVertexFace)->Unit(benchmark::kMillisecond)->Iterations(2);

}  // namespace

BENCHMARK_MAIN();
