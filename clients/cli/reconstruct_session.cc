// articula reconstruct SESSION -o DIR: every 3D frame of a recorded session
// (or every Nth) into files named by 3D frame index, plus DIR/summary.json.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "clients/cli/reconstruct_session.h"
#include "pipeline/core/json_string.h"
#include "drivers/replay/session_depth.h"
#include "pipeline/io/atomic_file.h"
#include "pipeline/io/output_files.h"
#include "pipeline/io/session.h"
#include "pipeline/mesh/grid_mesh.h"
#include "pipeline/sync/group_assembler.h"
#include "pipeline/triangulate/triangulator.h"

namespace articula::cli {

namespace fs = std::filesystem;

Expected<SessionSummary> ReconstructSession(const SessionJob& job) {
  if (job.every < 1) return Status::Error("--every: expected a positive integer");
  for (const auto& f : job.formats)
    if (f != "pcd" && f != "ply" && f != "png") return Status::Error("--format: unknown format '" + f + "' (expected pcd, ply, png)");
  auto rig = drivers::ReadRig(job.session);
  if (!rig) return rig.status();
  std::error_code ec;
  fs::create_directories(job.output_dir, ec);
  if (ec) return Status::Error(job.output_dir + ": cannot create directory (" + ec.message() + ")");

  const auto t0 = std::chrono::steady_clock::now();
  double valid_sum = 0;
  uint64_t written = 0;
  auto stats = drivers::ForEachDepthField(
      job.session, *rig, job.triangulator, [&](uint64_t index) { return index % static_cast<uint64_t>(job.every) == 0; },
      [&](const drivers::DepthFrame& frame, bool*) -> Status {
        const DepthField& depth = *frame.depth;
        char stem[32];
        std::snprintf(stem, sizeof stem, "%06llu", static_cast<unsigned long long>(frame.index));
        std::vector<std::string> outputs;
        for (const auto& ext : job.formats) outputs.push_back((fs::path(job.output_dir) / (stem + ("." + ext))).string());
        if (!outputs.empty())
          if (Status s = io::WriteOutputs(depth, job.mesh, outputs); !s) return s;
        valid_sum += static_cast<double>(depth.CountValid()) / (depth.width() * depth.height());
        if (++written % 50 == 0)
          std::fprintf(stderr, "articula reconstruct: %llu 3D frames done (index %llu)\n",
                       static_cast<unsigned long long>(written), static_cast<unsigned long long>(frame.index));
        return Status::Ok();
      });
  if (!stats) return stats.status();
  if (stats->groups.frames_in == 0) return Status::Error(job.session + ": session has no camera frames");
  SessionSummary s;
  s.wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  s.frames = stats->groups.frames_in;
  s.groups = stats->groups.groups;
  s.groups_dropped = stats->groups.groups_dropped;
  s.frames_dropped = stats->groups.frames_dropped;
  s.sequence_gaps = stats->groups.sequence_gaps;
  s.reconstructed = stats->reconstructed;
  s.valid_fraction = s.reconstructed ? valid_sum / static_cast<double>(s.reconstructed) : 0.0;
  s.compute_ms = stats->compute_ms;
  s.warning = stats->info.file.warning;
  const io::SessionInfo* info = &stats->info;

  std::ostringstream j;
  j << "{\n  \"session\": " << JsonString(job.session) << ",\n  \"codec\": " << JsonString(rig->codec.name) << ",\n  \"frames\": " << s.frames
    << ",\n  \"groups\": " << s.groups << ",\n  \"groups_dropped\": " << s.groups_dropped << ",\n  \"frames_dropped\": "
    << s.frames_dropped << ",\n  \"sequence_gaps\": " << s.sequence_gaps << ",\n  \"every\": " << job.every
    << ",\n  \"reconstructed\": " << s.reconstructed << ",\n  \"valid_fraction_mean\": " << s.valid_fraction
    << ",\n  \"decode_triangulate_ms_per_frame\": " << (s.reconstructed ? s.compute_ms / s.reconstructed : 0.0)
    << ",\n  \"wall_ms\": " << s.wall_ms << ",\n  \"complete_file\": " << (info->file.complete ? "true" : "false")
    << ",\n  \"warning\": " << JsonString(s.warning) << "\n}\n";
  if (Status st = io::WriteFileAtomically((fs::path(job.output_dir) / "summary.json").string(), j.str()); !st) return st;
  return s;
}

}  // namespace articula::cli
