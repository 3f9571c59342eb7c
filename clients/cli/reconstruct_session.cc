// articula reconstruct SESSION -o DIR: every 3D frame of a recorded session
// (or every Nth) into files named by 3D frame index, plus DIR/summary.json.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "clients/cli/reconstruct_session.h"
#include "clients/cli/json_string.h"
#include "pipeline/io/atomic_file.h"
#include "pipeline/io/output_files.h"
#include "pipeline/io/session.h"
#include "pipeline/mesh/grid_mesh.h"
#include "pipeline/sync/group_assembler.h"
#include "pipeline/triangulate/triangulator.h"

namespace articula::cli {

namespace fs = std::filesystem;

namespace {

class Reconstructor final : public io::SessionVisitor {
 public:
  Reconstructor(const SessionJob& job, std::unique_ptr<codec::Codec> codec, Triangulator triangulator)
      : job_(job), codec_(std::move(codec)), triangulator_(std::move(triangulator)),
        assembler_({codec_->PatternCount()}) {}

  void OnFrame(const CameraFrame& frame) override {
    if (!error_.empty()) return;
    if (!have_first_) {
      first_sequence_ = frame.sequence;
      have_first_ = true;
    }
    auto group = assembler_.Push(frame);
    if (!group) return;
    const uint64_t index = (group->first_sequence - first_sequence_) / codec_->PatternCount();
    if (index % job_.every != 0) return;
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<cv::Mat> images;
    for (const auto& f : group->frames) images.push_back(f.image);
    if (Status s = codec_->Decode(images, &decoded_); !s) return Fail(s.message());
    if (Status s = triangulator_.Triangulate(&decoded_, &depth_); !s) return Fail(s.message());
    compute_ms_ += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    char stem[32];
    std::snprintf(stem, sizeof stem, "%06llu", static_cast<unsigned long long>(index));
    std::vector<std::string> outputs;
    for (const auto& ext : job_.formats) outputs.push_back((fs::path(job_.output_dir) / (stem + ("." + ext))).string());
    if (!outputs.empty())
      if (Status s = io::WriteOutputs(depth_, job_.mesh, outputs); !s) return Fail(s.message());
    valid_sum_ += static_cast<double>(depth_.CountValid()) / (depth_.width() * depth_.height());
    ++reconstructed_;
    if (reconstructed_ % 50 == 0)
      std::fprintf(stderr, "articula reconstruct: %llu 3D frames done (index %llu)\n",
                   static_cast<unsigned long long>(reconstructed_), static_cast<unsigned long long>(index));
  }

  void Finish() { assembler_.Finish(); }
  const std::string& error() const { return error_; }
  uint64_t reconstructed() const { return reconstructed_; }
  double compute_ms() const { return compute_ms_; }
  double valid_mean() const { return reconstructed_ ? valid_sum_ / reconstructed_ : 0.0; }
  const sync::GroupStats& stats() const { return assembler_.stats(); }

 private:
  void Fail(const std::string& m) {
    if (error_.empty()) error_ = m;
  }
  const SessionJob& job_;
  std::unique_ptr<codec::Codec> codec_;
  Triangulator triangulator_;
  sync::GroupAssembler assembler_;
  codec::DecodedGroup decoded_;
  DepthField depth_;
  bool have_first_ = false;
  uint64_t first_sequence_ = 0, reconstructed_ = 0;
  double compute_ms_ = 0, valid_sum_ = 0;
  std::string error_;
};

// The rig's description, read first in a pass that skips the chunks, so the
// decoder exists before the first frame wherever the metadata sits.
Expected<io::RigDescription> ReadRig(const std::string& path) {
  auto info = io::ReadSessionHeader(path);
  if (!info) return info.status();
  if (!info->has_rig)
    return Status::Error(path + ": no rig description (expected metadata '" + std::string(io::kRigMetadata) +
                         "' and attachment '" + io::kCalibrationAttachment + "')");
  return info->rig;
}

}  // namespace

Expected<SessionSummary> ReconstructSession(const SessionJob& job) {
  if (job.every < 1) return Status::Error("--every: expected a positive integer");
  for (const auto& f : job.formats)
    if (f != "pcd" && f != "ply" && f != "png") return Status::Error("--format: unknown format '" + f + "' (expected pcd, ply, png)");
  auto rig = ReadRig(job.session);
  if (!rig) return rig.status();
  codec::CodecOptions options = rig->codec;
  options.projector_size = rig->calibration.projector_size;
  auto codec = codec::CreateCodec(options);
  if (!codec) return Status::Error(job.session + ": rig description: " + codec.message());
  auto triangulator = Triangulator::Create(rig->calibration, job.triangulator);
  if (!triangulator) return Status::Error(job.session + ": rig description: " + triangulator.message());
  std::error_code ec;
  fs::create_directories(job.output_dir, ec);
  if (ec) return Status::Error(job.output_dir + ": cannot create directory (" + ec.message() + ")");

  const auto t0 = std::chrono::steady_clock::now();
  Reconstructor r(job, std::move(*codec), std::move(*triangulator));
  auto info = io::ReadSession(job.session, &r);
  if (!info) return info.status();
  r.Finish();
  if (!r.error().empty()) return Status::Error(r.error());
  if (r.stats().frames_in == 0) return Status::Error(job.session + ": session has no camera frames");
  SessionSummary s;
  s.wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  s.frames = r.stats().frames_in;
  s.groups = r.stats().groups;
  s.groups_dropped = r.stats().groups_dropped;
  s.frames_dropped = r.stats().frames_dropped;
  s.sequence_gaps = r.stats().sequence_gaps;
  s.reconstructed = r.reconstructed();
  s.valid_fraction = r.valid_mean();
  s.compute_ms = r.compute_ms();
  s.warning = info->file.warning;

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
