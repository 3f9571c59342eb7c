#include "pipeline/reconstruct/session_reconstruction.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "pipeline/core/json_string.h"
#include "pipeline/io/atomic_file.h"
#include "pipeline/io/output_files.h"
#include "pipeline/io/session.h"
#include "pipeline/mesh/grid_mesh.h"
#include "pipeline/reconstruct/session_depth.h"
#include "pipeline/triangulate/triangulator.h"

namespace articula::reconstruct {

namespace fs = std::filesystem;

Expected<SessionSummary> ReconstructSession(const SessionJob& job) {
  if (job.every < 1) return Status::Error("--every: expected a positive integer");
  for (const auto& f : job.formats)
    if (f != "pcd" && f != "ply" && f != "png") return Status::Error("--format: unknown format '" + f + "' (expected pcd, ply, png)");
  auto rig = ReadRig(job.session);
  if (!rig) return rig.status();
  std::error_code ec;
  fs::create_directories(job.output_dir, ec);
  if (ec) return Status::Error(job.output_dir + ": cannot create directory (" + ec.message() + ")");

  const auto t0 = std::chrono::steady_clock::now();
  double valid_sum = 0;
  uint64_t written = 0;
  auto stats = ForEachDepthField(
      job.session, *rig, job.triangulator, [&](uint64_t index) { return index % static_cast<uint64_t>(job.every) == 0; },
      [&](const DepthFrame& frame, bool*) -> Status {
        const DepthField& depth = *frame.depth;
        char stem[32];
        std::snprintf(stem, sizeof stem, "%06llu", static_cast<unsigned long long>(frame.id.index));
        std::vector<std::string> outputs;
        for (const auto& ext : job.formats) outputs.push_back((fs::path(job.output_dir) / (stem + ("." + ext))).string());
        if (!outputs.empty())
          if (Status s = io::WriteOutputs(depth, job.mesh, outputs); !s) return s;
        valid_sum += static_cast<double>(depth.CountValid()) / (depth.width() * depth.height());
        if (++written % 50 == 0)
          std::fprintf(stderr, "articula reconstruct: %llu 3D frames done (index %llu)\n",
                       static_cast<unsigned long long>(written), static_cast<unsigned long long>(frame.id.index));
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
  s.frames_without_pattern = stats->patterns.unknown;
  s.trigger_glitches = stats->patterns.trigger_glitches;
  s.duplicate_triggers = stats->patterns.duplicate_triggers;
  s.timestamp_jumps = stats->patterns.timestamp_jumps;
  s.pattern_sync = sync::PatternSourceName(rig->sync.patterns.mode);
  s.reconstructed = stats->reconstructed;
  s.valid_fraction = s.reconstructed ? valid_sum / static_cast<double>(s.reconstructed) : 0.0;
  s.compute_ms = stats->compute_ms;
  s.warning = stats->info.file.warning;
  const io::SessionInfo* info = &stats->info;

  std::ostringstream j;
  j << "{\n  \"session\": " << JsonString(job.session) << ",\n  \"codec\": " << JsonString(rig->codec.name) << ",\n  \"pattern_sync\": " << JsonString(s.pattern_sync) << ",\n  \"frames\": " << s.frames
    << ",\n  \"groups\": " << s.groups << ",\n  \"groups_dropped\": " << s.groups_dropped << ",\n  \"frames_dropped\": "
    << s.frames_dropped << ",\n  \"sequence_gaps\": " << s.sequence_gaps
    << ",\n  \"frames_without_pattern\": " << s.frames_without_pattern << ",\n  \"trigger_glitches\": "
    << s.trigger_glitches << ",\n  \"duplicate_triggers\": " << s.duplicate_triggers
    << ",\n  \"timestamp_jumps\": " << s.timestamp_jumps << ",\n  \"every\": " << job.every
    << ",\n  \"reconstructed\": " << s.reconstructed << ",\n  \"valid_fraction_mean\": " << s.valid_fraction
    << ",\n  \"decode_triangulate_ms_per_frame\": " << (s.reconstructed ? s.compute_ms / s.reconstructed : 0.0)
    << ",\n  \"wall_ms\": " << s.wall_ms << ",\n  \"complete_file\": " << (info->file.complete ? "true" : "false")
    << ",\n  \"warning\": " << JsonString(s.warning) << "\n}\n";
  if (Status st = io::WriteFileAtomically((fs::path(job.output_dir) / "summary.json").string(), j.str()); !st) return st;
  return s;
}

}  // namespace articula::reconstruct
