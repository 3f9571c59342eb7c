// One pattern group from images to output files: the work behind
// `articula reconstruct` and the demo, shared so both behave the same.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "pipeline/codec/codec_factory.h"
#include "pipeline/core/calibration.h"
#include "pipeline/core/depth_field.h"
#include "pipeline/core/status.h"
#include "pipeline/mesh/grid_mesh.h"
#include "pipeline/triangulate/triangulator.h"

namespace articula::cli {

struct ReconstructJob {
  Calibration calibration;
  codec::CodecOptions codec;  // projector_size is taken from the calibration
  Triangulator::Options triangulator;
  mesh::GridMeshOptions mesh;
  std::vector<std::string> outputs;
};

struct ReconstructSummary {
  int valid_points = 0;
  int pixels = 0;
  double decode_ms = 0, triangulate_ms = 0, write_ms = 0;
  DepthField depth;
  std::string Line(const std::vector<std::string>& outputs) const;
};

// Frames must already match the codec's count and the calibration's size
// (CheckFrames below gives the user-facing errors for files).
Expected<ReconstructSummary> RunReconstructJob(const ReconstructJob& job, const std::vector<cv::Mat>& frames);

// Reads the images, checking count against the codec and size against the
// calibration, with errors naming the file.
Expected<std::vector<cv::Mat>> ReadFramesForJob(const ReconstructJob& job, const std::vector<std::string>& paths);

}  // namespace articula::cli
