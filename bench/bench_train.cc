// Training speed and memory (docs/PERFORMANCE.md): the trainer's two
// passes, PCA and clustering on a registered sequence of synthetic faces.
//
//   articula_bench_train [--frames 2000] [--vertices 20000] [--components 50] [--pca-every 10]
//
// Writes the registered file first (not timed): a flat grid face whose
// lower half moves with 8 smooth articulation fields driven by independent
// random walks, plus 0.05 mm of noise, every frame labelled with one of 40
// phones. Then one JSON line: the stages' times, the wall time, the file's
// size and the process's peak resident memory before and after training
// (getrusage), to compare with the PCA sample and the model's own size.
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>

#include "pipeline/model/trainer.h"
#include "tests/support/synthetic_registered.h"

namespace {

using namespace articula;

double PeakRssMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

}  // namespace

int main(int argc, char** argv) {
  int frames = 2000, vertices = 20000, components = 50, every = 10;
  for (int i = 1; i + 1 < argc; i += 2) {
    const int v = std::atoi(argv[i + 1]);
    if (std::strcmp(argv[i], "--frames") == 0) frames = v;
    else if (std::strcmp(argv[i], "--vertices") == 0) vertices = v;
    else if (std::strcmp(argv[i], "--components") == 0) components = v;
    else if (std::strcmp(argv[i], "--pca-every") == 0) every = v;
    else {
      std::fprintf(stderr, "unknown option %s\n", argv[i]);
      return 2;
    }
  }
  // A face about 140 mm wide, 1 mm between vertices, mouth markers at y 50.
  const int cols = 140, rows = std::max(2, vertices / cols);
  testing::GridFace face(cols, rows, 1, -70, -rows / 2.0f, 500);
  face.mouth_markers = {{0, 44}, {0, 57}, {-25, 50}, {25, 50}};
  const std::string path = (std::filesystem::temp_directory_path() / "articula_bench_train.mcap").string();
  std::mt19937 rng(7);
  std::normal_distribution<double> g;
  constexpr int kFields = 8;
  std::vector<double> drive(kFields, 0);
  std::vector<std::array<double, 3>> centre(kFields);
  for (auto& c : centre) c = {g(rng) * 20, 40 + g(rng) * 10, 8 + std::abs(g(rng)) * 6};
  const Status written = testing::WriteSyntheticRegistered(
      path, face, static_cast<size_t>(frames),
      [&](size_t, std::vector<float>* shape, std::vector<uint8_t>*, std::string*) {
        for (double& d : drive) d = 0.9 * d + 0.5 * g(rng);
        for (size_t i = 0; i < face.count(); ++i) {
          double dy = 0, dz = 0;
          for (int k = 0; k < kFields; ++k) {
            const double ex = face.x(i) - centre[k][0], ey = face.y(i) - centre[k][1];
            const double w = std::exp(-(ex * ex + ey * ey) / (2 * centre[k][2] * centre[k][2]));
            dy += drive[k] * w;
            dz += 0.3 * drive[(k + 1) % kFields] * w;
          }
          (*shape)[3 * i] += static_cast<float>(0.05 * g(rng));
          (*shape)[3 * i + 1] += static_cast<float>(dy + 0.05 * g(rng));
          (*shape)[3 * i + 2] += static_cast<float>(dz + 0.05 * g(rng));
        }
      });
  if (!written) {
    std::fprintf(stderr, "%s\n", written.message().c_str());
    return 1;
  }
  model::SessionLabels labels;
  for (int f = 0; f < frames; ++f) {
    // Built with append: GCC 12 gives a false -Wrestrict on "P" + std::string.
    std::string phone(1, 'P');
    phone.append(std::to_string((f / 4) % 40));
    labels[static_cast<uint64_t>(f)] = {phone, phone, static_cast<uint32_t>(f / 4)};
  }
  model::TrainOptions o;
  o.pca.components = components;
  o.pca_every = every;
  const double rss_before = PeakRssMb();
  model::TrainCounts counts;
  const auto t0 = std::chrono::steady_clock::now();
  auto space = model::TrainVisemeSpace({{path, {0}}}, {labels}, o, &counts);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!space) {
    std::fprintf(stderr, "%s\n", space.message().c_str());
    return 1;
  }
  const double d = 3.0 * static_cast<double>(space->vertices.size());
  const double sample_mb = d * static_cast<double>(counts.pca_samples) * 4 / 1e6;
  const double model_mb = d * (2.0 * static_cast<double>(space->components()) + 2) * 4 / 1e6;
  std::printf("{\"frames\":%d,\"vertices\":%zu,\"components\":%d,\"pca_samples\":%llu,\"file_mb\":%.1f,"
              "\"sample_s\":%.3f,\"pca_s\":%.3f,\"project_s\":%.3f,\"cluster_s\":%.4f,\"wall_s\":%.3f,"
              "\"peak_rss_before_mb\":%.1f,\"peak_rss_mb\":%.1f,\"pca_sample_mb\":%.1f,\"model_mb\":%.1f}\n",
              frames, space->vertices.size(), space->components(), static_cast<unsigned long long>(counts.pca_samples),
              static_cast<double>(std::filesystem::file_size(path)) / 1e6, counts.sample_ms / 1e3, counts.pca_ms / 1e3,
              counts.project_ms / 1e3, counts.cluster_ms / 1e3, wall, rss_before, PeakRssMb(), sample_mb, model_mb);
  std::filesystem::remove(path);
  return 0;
}
