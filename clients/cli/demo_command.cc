// articula demo: the main job on built-in data. The virtual rig films three
// seconds of the face speaking a built-in sentence (Festival) into a session
// with its ground truth; the session is reconstructed frame by frame into a
// picture sequence (and clouds and meshes for every 10th frame), scored
// against the ground truth, and laid out as a contact sheet. With the shared
// SLStudio captures present, the real skull is reconstructed too.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "clients/cli/args.h"
#include "clients/cli/commands.h"
#include "clients/cli/reconstruct_job.h"
#include "pipeline/reconstruct/session_reconstruction.h"
#include "clients/cli/simulate_job.h"
#include "pipeline/io/atomic_file.h"
#include "pipeline/io/calibration_io.h"
#include "pipeline/io/npy.h"
#include "pipeline/io/pcd.h"

namespace articula::cli {

namespace fs = std::filesystem;

namespace {

int Fail(const std::string& message) {
  std::fprintf(stderr, "articula demo: error: %s\n", message.c_str());
  return 2;
}

std::vector<std::string> Outputs(const fs::path& dir, const std::string& stem) {
  return {(dir / (stem + ".pcd")).string(), (dir / (stem + ".ply")).string(), (dir / (stem + ".png")).string()};
}

// The phone spoken at t, for the labels.
std::string PhoneAt(const std::vector<speech::Phone>& phones, double t) {
  for (const speech::Phone& p : phones)
    if (t >= p.start_s && t < p.end_s) return p.name;
  return "pau";
}

// Point error of reconstructed 3D frames against the rig's ground truth, over
// valid pixels that are lit and away from discontinuities.
struct Score {
  double sum2 = 0;
  int64_t n = 0, far = 0, clean = 0, clean_valid = 0;
};

Status ScoreFrame(const fs::path& cloud, const fs::path& truth_dir, const std::string& stem, Score* score) {
  auto got = io::ReadPcd(cloud.string());
  if (!got) return got.status();
  auto want = io::ReadPcd((truth_dir / (stem + ".pcd")).string());
  if (!want) return want.status();
  auto labels = io::ReadNpy((truth_dir / (stem + "_labels.npy")).string());
  if (!labels) return labels.status();
  const cv::Mat3b l = *labels;
  for (int y = 0; y < l.rows; ++y)
    for (int x = 0; x < l.cols; ++x) {
      const bool clean = l(y, x)[1] && !l(y, x)[2];
      const cv::Vec3f p = got->points_mm(y, x);
      const bool valid = !std::isnan(p[2]);
      score->clean += clean;
      score->clean_valid += clean && valid;
      if (!valid || !clean) continue;
      const double e = cv::norm(cv::Vec3d(p) - cv::Vec3d(want->points_mm(y, x)));
      if (e > 5) {
        ++score->far;
        continue;
      }
      score->sum2 += e * e;
      ++score->n;
    }
  return Status::Ok();
}

// Every `step`th picture of the sequence in a grid, each labelled with its 3D
// frame, time and phone.
Status ContactSheet(const fs::path& frames_dir, uint64_t groups, int step, const std::vector<speech::Phone>& phones,
                    const std::string& path) {
  constexpr int kColumns = 6, kTileW = 320, kTileH = 240;
  std::vector<uint64_t> picks;
  for (uint64_t g = 0; g < groups; g += step) picks.push_back(g);
  const int rows = static_cast<int>((picks.size() + kColumns - 1) / kColumns);
  cv::Mat3b sheet(rows * kTileH, kColumns * kTileW, cv::Vec3b(40, 40, 40));
  for (size_t i = 0; i < picks.size(); ++i) {
    char stem[24];
    std::snprintf(stem, sizeof stem, "%06llu", static_cast<unsigned long long>(picks[i]));
    const fs::path png = frames_dir / (std::string(stem) + ".png");
    cv::Mat tile = cv::imread(png.string(), cv::IMREAD_COLOR);
    if (tile.empty()) return Status::Error(png.string() + ": cannot read the picture back");
    cv::resize(tile, tile, cv::Size(kTileW, kTileH), 0, 0, cv::INTER_AREA);
    const double t = (picks[i] * 5 + 2) / 200.0;
    char label[64];
    std::snprintf(label, sizeof label, "#%llu  %.3f s  /%s/", static_cast<unsigned long long>(picks[i]), t,
                  PhoneAt(phones, t).c_str());
    cv::putText(tile, label, cv::Point(8, 20), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
    tile.copyTo(sheet(cv::Rect(static_cast<int>(i % kColumns) * kTileW, static_cast<int>(i / kColumns) * kTileH, kTileW, kTileH)));
  }
  std::vector<uint8_t> bytes;
  if (!cv::imencode(".png", sheet, bytes)) return Status::Error(path + ": cannot encode the contact sheet");
  return io::WriteFileAtomically(path, std::string(bytes.begin(), bytes.end()));
}

int SpeakingFace(const fs::path& out) {
  constexpr const char* kSentence = "The birch canoe slid on the smooth planks.";
  const fs::path session = out / "session.mcap", truth = out / "truth", frames = out / "frames", clouds = out / "clouds";
  std::error_code ec;
  for (const fs::path& p : {truth, frames, clouds}) fs::remove_all(p, ec);
  fs::remove(session, ec);

  std::printf("[1/3] virtual rig: the face says \"%s\" (Festival), filmed at 200 Hz with ps3+2\n", kSentence);
  std::fflush(stdout);
  SimulateJob job;
  job.sentences = {kSentence};
  job.seconds = 3.0;
  job.ground_truth_dir = truth.string();
  job.truth_every = 10;  // the frames scored below
  job.output = session.string();
  auto sim = RunSimulateJob(job);
  if (!sim) return Fail(sim.message());
  std::printf("      session      %s (%.1f s, %llu camera frames, %.0f MB; rendered at %.0f frames/s)\n",
              session.string().c_str(), sim->seconds, static_cast<unsigned long long>(sim->frames),
              fs::file_size(session) / 1e6, sim->frames_per_s);
  std::printf("      ground truth %s (every 10th 3D frame: depth, surface coordinates; every frame: markers, "
              "articulation, pose; phones; truth.json)\n",
              truth.string().c_str());

  std::printf("[2/3] reconstruct every 3D frame of the session\n");
  std::fflush(stdout);
  reconstruct::SessionJob pictures;
  pictures.session = session.string();
  pictures.output_dir = frames.string();
  pictures.formats = {"png"};
  auto rec = reconstruct::ReconstructSession(pictures);
  if (!rec) return Fail(rec.message());
  reconstruct::SessionJob every10 = pictures;
  every10.output_dir = clouds.string();
  every10.formats = {"pcd", "ply"};
  every10.every = 10;
  auto rec10 = reconstruct::ReconstructSession(every10);
  if (!rec10) return Fail(rec10.message());
  Score score;
  for (uint64_t g = 0; g < sim->groups; g += 10) {
    char stem[24];
    std::snprintf(stem, sizeof stem, "%06llu", static_cast<unsigned long long>(g));
    if (Status s = ScoreFrame(clouds / (std::string(stem) + ".pcd"), truth, stem, &score); !s) return Fail(s.message());
  }
  std::printf("      %llu 3D frames, mean valid %.1f%% of the image, %.2f ms per frame\n",
              static_cast<unsigned long long>(rec->reconstructed), 100 * rec->valid_fraction,
              rec->reconstructed ? rec->compute_ms / rec->reconstructed : 0.0);
  std::printf("      against the ground truth (every 10th frame, lit pixels away from edges): RMS %.3f mm, "
              "%.2f%% valid, %.3f%% beyond 5 mm\n",
              score.n ? std::sqrt(score.sum2 / score.n) : 0.0, 100.0 * score.clean_valid / std::max<int64_t>(score.clean, 1),
              100.0 * score.far / std::max<int64_t>(score.n + score.far, 1));
  std::printf("      pictures     %s/000000.png ... (one per 3D frame)\n", frames.string().c_str());
  std::printf("      clouds       %s/*.pcd, meshes %s/*.ply (every 10th frame)\n", clouds.string().c_str(),
              clouds.string().c_str());

  std::printf("[3/3] contact sheet of the moving face\n");
  const std::string sheet = (out / "contact_sheet.png").string();
  if (Status s = ContactSheet(frames, sim->groups, 4, sim->phones, sheet); !s) return Fail(s.message());
  std::printf("      contact sheet %s (every 4th 3D frame, 0.1 s apart)\n", sheet.c_str());
  return 0;
}

int Skull(const fs::path& shared, const fs::path& out) {
  const fs::path data = shared / "data" / "slstudio";
  if (!fs::is_directory(data)) {
    std::printf("[skull] real skull: skipped, %s not found (pass --shared DIR)\n", data.string().c_str());
    return 0;
  }
  auto calibration = io::ReadCalibration((data / "calibration.xml").string());
  if (!calibration) return Fail(calibration.message());
  struct Set { const char* dir; const char* codec; int count; };
  for (const Set& set : {Set{"skull_2x3", "ps2x3", 6}, Set{"skull_gray", "gray", 12}}) {
    ReconstructJob job;
    job.calibration = *calibration;
    job.codec.name = set.codec;
    job.outputs = Outputs(out, set.dir);
    std::vector<std::string> paths;
    for (int i = 0; i < set.count; ++i) {
      char name[32];
      std::snprintf(name, sizeof name, "frameSeq_%02d.png", i);
      paths.push_back((data / set.dir / name).string());
    }
    auto frames = ReadFramesForJob(job, paths);
    if (!frames) return Fail(frames.message());
    auto summary = RunReconstructJob(job, *frames);
    if (!summary) return Fail(summary.message());
    std::printf("[skull] real skull, %s with %s: %s\n", set.dir, set.codec, summary->Line({}).c_str());
    std::printf("      point cloud  %s\n      mesh         %s\n      picture      %s\n", job.outputs[0].c_str(),
                job.outputs[1].c_str(), job.outputs[2].c_str());
  }
  return 0;
}

}  // namespace

int DemoCommand(int argc, char** argv) {
  auto args = ParseArgs(argc, argv, 1, {"--shared", "-o"}, {"--help", "-h"}, {});
  if (!args) return Fail(args.message());
  if (args->Has("--help") || args->Has("-h")) {
    std::printf("usage: articula demo [--shared DIR] -o DIR\n");
    return 0;
  }
  const fs::path out = args->Get("-o", "demo_out");
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) return Fail(out.string() + ": cannot create directory (" + ec.message() + ")");
  if (int rc = SpeakingFace(out); rc != 0) return rc;
  if (args->Has("--shared")) return Skull(args->Get("--shared"), out);
  std::printf("[skull] real skull: skipped (no --shared DIR given)\n");
  return 0;
}

}  // namespace articula::cli
