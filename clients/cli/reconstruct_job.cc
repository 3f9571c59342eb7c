#include "clients/cli/reconstruct_job.h"

#include <chrono>
#include <cstdio>

#include "pipeline/io/image_io.h"
#include "pipeline/io/output_files.h"

namespace articula::cli {

namespace {
double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

std::string ReconstructSummary::Line(const std::vector<std::string>& outputs) const {
  char buf[256];
  std::snprintf(buf, sizeof buf, "%d valid points of %d pixels (%.1f%%) in %.1f ms (decode %.1f ms, triangulate %.1f ms)",
                valid_points, pixels, pixels ? 100.0 * valid_points / pixels : 0.0, decode_ms + triangulate_ms,
                decode_ms, triangulate_ms);
  std::string line = buf;
  if (!outputs.empty()) {
    line += "; wrote";
    for (const auto& o : outputs) line += " " + o;
  }
  return line;
}

Expected<std::vector<cv::Mat>> ReadFramesForJob(const ReconstructJob& job, const std::vector<std::string>& paths) {
  codec::CodecOptions options = job.codec;
  options.projector_size = job.calibration.projector_size;
  auto codec = codec::CreateCodec(options);
  if (!codec) return codec.status();
  const int expected = (*codec)->PatternCount();
  if (static_cast<int>(paths.size()) != expected)
    return Status::Error("codec " + options.name + " needs " + std::to_string(expected) + " images, got " +
                         std::to_string(paths.size()));
  std::vector<cv::Mat> frames;
  for (const auto& p : paths) {
    auto image = io::ReadGreyImage(p);
    if (!image) return image.status();
    if (image->size() != job.calibration.camera_size)
      return Status::Error(p + ": image is " + std::to_string(image->cols) + "x" + std::to_string(image->rows) +
                           ", the calibration's camera is " + std::to_string(job.calibration.camera_size.width) + "x" +
                           std::to_string(job.calibration.camera_size.height));
    frames.push_back(*image);
  }
  return frames;
}

Expected<ReconstructSummary> RunReconstructJob(const ReconstructJob& job, const std::vector<cv::Mat>& frames) {
  if (Status s = io::CheckOutputPaths(job.outputs); !s && !job.outputs.empty()) return s;
  codec::CodecOptions options = job.codec;
  options.projector_size = job.calibration.projector_size;
  auto codec = codec::CreateCodec(options);
  if (!codec) return codec.status();
  auto triangulator = Triangulator::Create(job.calibration, job.triangulator);
  if (!triangulator) return triangulator.status();
  std::string error;
  if (!job.mesh.IsValid(&error)) return Status::Error(error);

  ReconstructSummary summary;
  codec::DecodedGroup decoded;
  auto t0 = std::chrono::steady_clock::now();
  if (Status s = (*codec)->Decode(frames, &decoded); !s) return s;
  summary.decode_ms = MsSince(t0);
  t0 = std::chrono::steady_clock::now();
  if (Status s = triangulator->Triangulate(&decoded, &summary.depth); !s) return s;
  summary.triangulate_ms = MsSince(t0);
  summary.valid_points = summary.depth.CountValid();
  summary.pixels = summary.depth.width() * summary.depth.height();
  if (!job.outputs.empty()) {
    t0 = std::chrono::steady_clock::now();
    if (Status s = io::WriteOutputs(summary.depth, job.mesh, job.outputs); !s) return s;
    summary.write_ms = MsSince(t0);
  }
  return summary;
}

}  // namespace articula::cli
