// articula demo: the main job on built-in data. Renders the built-in scene
// through the virtual rig with the default codec, reconstructs it, writes a
// point cloud, a mesh and a picture, and scores the result against the
// scene's exact geometry. With the shared SLStudio captures present, does the
// same for the real skull.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "clients/cli/args.h"
#include "clients/cli/commands.h"
#include "clients/cli/reconstruct_job.h"
#include "pipeline/io/calibration_io.h"
#include "pipeline/sim/analytic_scene.h"
#include "pipeline/sim/default_rig.h"
#include "pipeline/speech/coarticulation.h"
#include "pipeline/sim/pattern_renderer.h"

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

int BuiltInScene(const fs::path& out) {
  ReconstructJob job;
  job.calibration = sim::DefaultRigCalibration();
  job.codec.name = "ps3+2";
  job.codec.projector_size = job.calibration.projector_size;
  job.outputs = Outputs(out, "scene");
  auto codec = codec::CreateCodec(job.codec);
  if (!codec) return Fail(codec.message());

  std::printf("[1/2] built-in scene: rendering %d ps3+2 patterns onto the virtual rig's head (mouth open, saying 'ah')\n",
              (*codec)->PatternCount());
  sim::HeadPose pose;
  pose.articulation = speech::PhoneTarget("aa");
  const sim::RenderedGroup group =
      sim::RenderPatterns(sim::FaceScene(pose), job.calibration, (*codec)->GeneratePatterns(), sim::RenderOptions());
  const fs::path frames_dir = out / "scene_frames";
  fs::create_directories(frames_dir);
  std::vector<cv::Mat> frames;
  std::string frame_list;
  for (size_t i = 0; i < group.frames.size(); ++i) {
    const std::string p = (frames_dir / ("frame_" + std::to_string(i) + ".png")).string();
    if (!cv::imwrite(p, group.frames[i])) return Fail(p + ": cannot write");
    frames.push_back(group.frames[i]);
    frame_list += " " + p;
  }
  const std::string rig = (out / "rig.xml").string();
  if (Status s = io::WriteCalibration(job.calibration, rig); !s) return Fail(s.message());

  auto summary = RunReconstructJob(job, frames);
  if (!summary) return Fail(summary.message());
  // Score against the exact scene: error along z over valid, lit, non-edge pixels.
  double sum2 = 0;
  int n = 0, far = 0;
  for (int y = 0; y < summary->depth.height(); ++y)
    for (int x = 0; x < summary->depth.width(); ++x) {
      if (!summary->depth.valid(y, x) || group.truth.edge(y, x)) continue;
      const double e = cv::norm(cv::Vec3d(summary->depth.points_mm(y, x)) - cv::Vec3d(group.truth.points_mm(y, x)));
      if (!std::isfinite(e)) continue;
      sum2 += e * e;
      ++n;
      far += e > 5.0;
    }
  std::printf("      %s\n", summary->Line({}).c_str());
  std::printf("      point error against the exact scene: RMS %.3f mm over %d pixels away from edges, %d beyond 5 mm\n",
              n ? std::sqrt(sum2 / n) : 0.0, n, far);
  std::printf("      point cloud  %s\n      mesh         %s\n      picture      %s\n", job.outputs[0].c_str(),
              job.outputs[1].c_str(), job.outputs[2].c_str());
  std::printf("      inputs       %s and%s\n", rig.c_str(), frame_list.c_str());
  return 0;
}

int Skull(const fs::path& shared, const fs::path& out) {
  const fs::path data = shared / "data" / "slstudio";
  if (!fs::is_directory(data)) {
    std::printf("[2/2] real skull: skipped, %s not found (pass --shared DIR)\n", data.string().c_str());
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
    std::printf("[2/2] real skull, %s with %s: %s\n", set.dir, set.codec, summary->Line({}).c_str());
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
  if (int rc = BuiltInScene(out); rc != 0) return rc;
  if (args->Has("--shared")) return Skull(args->Get("--shared"), out);
  std::printf("[2/2] real skull: skipped (no --shared DIR given)\n");
  return 0;
}

}  // namespace articula::cli
