// articula reconstruct: one pattern group of images to point cloud, mesh and picture.
#include <cstdio>

#include "clients/cli/args.h"
#include "clients/cli/commands.h"
#include "clients/cli/reconstruct_job.h"
#include "pipeline/io/calibration_io.h"
#include "pipeline/io/output_files.h"

namespace articula::cli {

namespace {

constexpr const char* kHelp =
    "usage: articula reconstruct --calibration FILE --codec NAME [codec options] -o OUT [-o OUT2 ...] IMAGE...\n\n"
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

}  // namespace

int ReconstructCommand(int argc, char** argv) {
  auto args = ParseArgs(argc, argv, 1,
                        {"--calibration", "--codec", "--periods", "--bits", "--threshold", "--min-angle",
                         "--max-depth-jump", "-o"},
                        {"--help", "-h"}, {"-o"});
  if (!args) return Fail(args.message() + " (see articula reconstruct --help)");
  if (args->Has("--help") || args->Has("-h")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  if (!args->Has("--calibration")) return Fail("missing --calibration FILE");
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
