// The pictures `articula register --preview DIR` writes, to check a
// registration by eye:
//   s0_f000120.png  the frame's texture with its markers and mouth rectangle;
//                   the reference texture painted where registration put the
//                   reference's vertices on the frame (eyes, nostrils and
//                   lips must land on the frame's own); below, on the
//                   reference grid: the reference, the frame warped onto it
//                   by the flow, and their difference (x4);
//   flow_s0_f000120.png  the flow on the reference grid (hue: direction,
//                   brightness: length, full at 10 mm) and its confident cells;
//   markers.png     every marker's track over each session on the reference
//                   texture, lost markers' last places crossed in red;
//   crop.png        the common crop on the reference grid.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "pipeline/core/status.h"
#include "pipeline/register/registration.h"

namespace articula::cli {

class Preview {
 public:
  static Expected<Preview> Create(const std::string& dir, const reg::ReferenceFace& reference);
  void Track(size_t session, const reg::FrameRegistration& frame);
  Status Frame(size_t session, uint64_t index, const DepthField& raw, const reg::FrameRegistration& frame);
  Status Finish(const cv::Mat1b& crop);

 private:
  Preview(std::string dir, const reg::ReferenceFace& reference) : dir_(std::move(dir)), ref_(&reference) {}
  Status Write(const std::string& name, const cv::Mat& image) const;
  std::string dir_;
  const reg::ReferenceFace* ref_;
  // Per session, per marker: its pixels in order (NaN once lost).
  std::vector<std::vector<std::vector<cv::Point2f>>> tracks_;
};

}  // namespace articula::cli
