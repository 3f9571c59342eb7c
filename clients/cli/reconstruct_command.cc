// articula reconstruct: one pattern group of images to point cloud, mesh and picture.
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "clients/cli/args.h"
#include "clients/cli/commands.h"
#include "clients/cli/reconstruct_job.h"
#include "pipeline/reconstruct/session_reconstruction.h"
#include "pipeline/io/calibration_io.h"
#include "pipeline/io/output_files.h"

namespace articula::cli {

namespace {

constexpr const char* kHelp =
    "usage: articula reconstruct --calibration FILE --codec NAME [codec options] -o OUT [-o OUT2 ...] IMAGE...\n"
    "       articula reconstruct SESSION.mcap -o DIR [--every N] [--format pcd,ply,png]\n\n"
    "  SESSION.mcap         a recorded session: every 3D frame (or every Nth) to DIR/000123.pcd ...\n"
    "                       and DIR/summary.json, with the session's own calibration and codec\n"
    "  --calibration FILE   OpenCV FileStorage calibration (.xml/.yml, SLStudio field names)\n"
    "  --codec NAME         ps3+2 (5 images), ps2x3 (6), ps3 (3), gray (2 + bits)\n"
    "  --periods N          fine periods across the projector (ps3+2: 8, ps2x3: 16, ps3: 1)\n"
    "  --bits N             gray-code bit frames (default 10)\n"
    "  --threshold X        mask threshold (phase: modulation 55; gray: white-black 20)\n"
    "  --min-angle DEG      reject rays meeting the column plane below this angle (default 4)\n"
    "  --max-depth-jump MM  mesh cells with a larger depth range are skipped (default 3)\n"
    "  -o OUT               output, by extension: .pcd point cloud, .ply mesh, .png picture\n"
    "  IMAGE...             the group's camera images in projection order\n";

int Fail(const std::string& message) {
  std::fprintf(stderr, "articula reconstruct: error: %s\n", message.c_str());
  return 2;
}

int ReconstructSessionCommand(const Args& args) {
  reconstruct::SessionJob job;
  job.session = args.positional[0];
  if (args.All("-o").size() != 1) return Fail("session mode needs exactly one -o DIR");
  job.output_dir = args.Get("-o");
  auto every = args.GetInt("--every", 1);
  if (!every) return Fail(every.message());
  job.every = *every;
  if (args.Has("--format")) {
    job.formats.clear();
    std::stringstream list(args.Get("--format"));
    for (std::string f; std::getline(list, f, ',');)
      if (!f.empty()) job.formats.push_back(f);
  }
  auto summary = reconstruct::ReconstructSession(job);
  if (!summary) return Fail(summary.message());
  if (!summary->warning.empty()) std::fprintf(stderr, "articula reconstruct: warning: %s\n", summary->warning.c_str());
  std::printf("%llu 3D frames reconstructed of %llu complete groups (%llu dropped), mean valid %.1f%%, "
              "%.2f ms per frame decode+triangulate; wrote %s/summary.json\n",
              static_cast<unsigned long long>(summary->reconstructed), static_cast<unsigned long long>(summary->groups),
              static_cast<unsigned long long>(summary->groups_dropped), 100 * summary->valid_fraction,
              summary->reconstructed ? summary->compute_ms / summary->reconstructed : 0.0, job.output_dir.c_str());
  return 0;
}

}  // namespace

int ReconstructCommand(int argc, char** argv) {
  auto args = ParseArgs(argc, argv, 1,
                        {"--calibration", "--codec", "--periods", "--bits", "--threshold", "--min-angle",
                         "--max-depth-jump", "-o", "--every", "--format"},
                        {"--help", "-h"}, {"-o"});
  if (!args) return Fail(args.message() + " (see articula reconstruct --help)");
  if (args->Has("--help") || args->Has("-h")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  const bool session_mode = !args->Has("--calibration") && args->positional.size() == 1 &&
                            std::filesystem::path(args->positional[0]).extension() == ".mcap";
  if (session_mode) return ReconstructSessionCommand(*args);
  if (args->Has("--every") || args->Has("--format")) return Fail("--every and --format apply to a SESSION.mcap input");
  if (!args->Has("--calibration")) return Fail("missing --calibration FILE (or give one SESSION.mcap)");
  if (!args->Has("--codec")) return Fail("missing --codec NAME (ps3+2, ps2x3, ps3, gray)");
  if (args->positional.empty()) return Fail("no images given");

  ReconstructJob job;
  job.outputs = args->All("-o");
  if (Status s = io::CheckOutputPaths(job.outputs); !s) return Fail(s.message());
  job.codec.name = args->Get("--codec");
  auto periods = args->GetInt("--periods", 0);
  auto bits = args->GetInt("--bits", 10);
  auto threshold = args->GetDouble("--threshold", -1.0);
  auto angle = args->GetDouble("--min-angle", job.triangulator.min_ray_plane_angle_deg);
  auto jump = args->GetDouble("--max-depth-jump", job.mesh.max_depth_jump_mm);
  for (const Status& s : {periods.status(), bits.status(), threshold.status(), angle.status(), jump.status()})
    if (!s) return Fail(s.message());
  if (args->Has("--periods") && *periods <= 0) return Fail("--periods: expected a positive integer");
  if (args->Has("--threshold") && *threshold < 0) return Fail("--threshold: expected a non-negative number");
  job.codec.periods = *periods;
  job.codec.bits = *bits;
  job.codec.threshold = *threshold;
  job.triangulator.min_ray_plane_angle_deg = *angle;
  job.mesh.max_depth_jump_mm = *jump;

  auto calibration = io::ReadCalibration(args->Get("--calibration"));
  if (!calibration) return Fail(calibration.message());
  job.calibration = *calibration;
  job.codec.projector_size = job.calibration.projector_size;
  std::string error;
  if (!job.codec.IsValid(&error)) return Fail(error);
  if (!job.triangulator.IsValid(&error)) return Fail(error);
  if (!job.mesh.IsValid(&error)) return Fail(error);

  auto frames = ReadFramesForJob(job, args->positional);
  if (!frames) return Fail(frames.message());
  auto summary = RunReconstructJob(job, *frames);
  if (!summary) return Fail(summary.message());
  std::printf("%s\n", summary->Line(job.outputs).c_str());
  return 0;
}

}  // namespace articula::cli
