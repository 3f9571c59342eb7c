#include "clients/cli/register_preview.h"

#include <cmath>
#include <cstdio>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace articula::cli {

namespace fs = std::filesystem;

Expected<Preview> Preview::Create(const std::string& dir, const reg::ReferenceFace& reference) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) return Status::Error("--preview " + dir + ": cannot create the directory");
  return Preview(dir, reference);
}

Status Preview::Write(const std::string& name, const cv::Mat& image) const {
  const std::string path = (fs::path(dir_) / name).string();
  try {
    if (cv::imwrite(path, image)) return Status::Ok();
  } catch (const cv::Exception&) {
  }
  return Status::Error("--preview: cannot write " + path);
}

void Preview::Track(size_t session, const reg::FrameRegistration& frame) {
  if (tracks_.size() <= session) tracks_.resize(session + 1);
  auto& t = tracks_[session];
  t.resize(frame.markers.size());
  for (size_t i = 0; i < frame.markers.size(); ++i)
    t[i].push_back(frame.markers[i].found ? cv::Point2f(frame.markers[i].pixel)
                                          : cv::Point2f(std::nanf(""), std::nanf("")));
}

namespace {

cv::Mat Bgr(const cv::Mat1b& grey) {
  cv::Mat out;
  cv::cvtColor(grey, out, cv::COLOR_GRAY2BGR);
  return out;
}

cv::Mat1b GreyOf(const reg::CylinderImage& image) {
  cv::Mat1b g;
  image.grey.convertTo(g, CV_8U);
  g.setTo(0, image.valid == 0);
  return g;
}

}  // namespace

Status Preview::Frame(size_t session, uint64_t index, const DepthField& raw, const reg::FrameRegistration& f) {
  const reg::ReferenceFace& ref = *ref_;
  const cv::Matx33d& k = ref.camera_matrix;
  // A: the frame, its markers and mouth rectangle.
  cv::Mat a = Bgr(raw.texture);
  cv::rectangle(a, f.mouth_rect, {0, 220, 255}, 1);
  for (size_t i = 0; i < f.markers.size(); ++i) {
    if (!f.markers[i].found) continue;
    const bool rigid = ref.roles.rigid[i];
    cv::circle(a, f.markers[i].pixel, 4, rigid ? cv::Scalar(0, 255, 0) : cv::Scalar(255, 160, 0), 1);
  }
  // B: the reference texture at the placed vertices, over the frame dimmed.
  cv::Mat1b dim = raw.texture * 0.35;
  cv::Mat b = Bgr(dim);
  for (size_t i = 0; i < ref.vertex_cells.size(); ++i) {
    if (!f.vertex_valid[i]) continue;
    const Eigen::Vector3d s(f.shape[3 * i], f.shape[3 * i + 1], f.shape[3 * i + 2]);
    const Eigen::Vector3d p = f.frame_from_reference.rotation * s + f.frame_from_reference.translation;
    const int x = static_cast<int>(std::lround(k(0, 0) * p.x() / p.z() + k(0, 2)));
    const int y = static_cast<int>(std::lround(k(1, 1) * p.y() / p.z() + k(1, 2)));
    const uint8_t g = ref.mesh.grey[i];
    // Vertices are 1 mm apart, pixels ~0.45 mm: a 3x3 splat closes the gaps.
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        if (x + dx >= 0 && y + dy >= 0 && x + dx < b.cols && y + dy < b.rows) b.at<cv::Vec3b>(y + dy, x + dx) = {g, g, g};
  }
  cv::Mat top;
  cv::hconcat(a, b, top);
  // C: on the reference grid.
  const cv::Mat1b ref_grey = GreyOf(ref.image);
  cv::Mat1f map_x(f.flow.flow.size()), map_y(f.flow.flow.size());
  for (int r = 0; r < map_x.rows; ++r)
    for (int c = 0; c < map_x.cols; ++c) {
      map_x(r, c) = static_cast<float>(c) + f.flow.flow(r, c)[0];
      map_y(r, c) = static_cast<float>(r) + f.flow.flow(r, c)[1];
    }
  cv::Mat1b warped, diff;
  cv::remap(GreyOf(f.image), warped, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
  cv::absdiff(ref_grey, warped, diff);
  diff = diff * 4;
  diff.setTo(0, ref.crop == 0);
  cv::Mat bottom;
  cv::hconcat(std::vector<cv::Mat>{Bgr(ref_grey), Bgr(warped), Bgr(diff)}, bottom);
  cv::resize(bottom, bottom, {top.cols, static_cast<int>(std::lround(bottom.rows * double(top.cols) / bottom.cols))});
  cv::Mat picture;
  cv::vconcat(top, bottom, picture);
  char name[64];
  std::snprintf(name, sizeof name, "s%zu_f%06llu.png", session, static_cast<unsigned long long>(index));
  if (Status s = Write(name, picture); !s) return s;

  // The flow: hue its direction, brightness its length (full at 10 mm).
  cv::Mat hsv(f.flow.flow.size(), CV_8UC3);
  const double cell_mm = ref.grid.height_step_mm;
  for (int r = 0; r < hsv.rows; ++r)
    for (int c = 0; c < hsv.cols; ++c) {
      const cv::Vec2f v = f.flow.flow(r, c);
      const double len = std::hypot(v[0], v[1]) * cell_mm;
      const double angle = std::atan2(v[1], v[0]);
      const bool inside = ref.image.valid(r, c) != 0;
      hsv.at<cv::Vec3b>(r, c) = {static_cast<uint8_t>((angle + M_PI) / (2 * M_PI) * 179),
                                 static_cast<uint8_t>(f.flow.confident(r, c) ? 255 : 120),
                                 static_cast<uint8_t>(inside ? std::min(255.0, 40 + 215 * len / 10) : 0)};
    }
  cv::Mat flow_bgr;
  cv::cvtColor(hsv, flow_bgr, cv::COLOR_HSV2BGR);
  std::snprintf(name, sizeof name, "flow_s%zu_f%06llu.png", session, static_cast<unsigned long long>(index));
  return Write(name, flow_bgr);
}

Status Preview::Finish(const cv::Mat1b& crop) {
  const reg::ReferenceFace& ref = *ref_;
  cv::Mat m = Bgr(ref.depth.texture);
  const cv::Scalar colours[] = {{0, 255, 0}, {255, 160, 0}, {255, 0, 255}, {0, 200, 255}};
  for (size_t s = 0; s < tracks_.size(); ++s)
    for (const auto& track : tracks_[s]) {
      cv::Point2f last(std::nanf(""), 0);
      for (const auto& p : track) {
        if (std::isnan(p.x)) {
          if (!std::isnan(last.x)) cv::drawMarker(m, last, {0, 0, 255}, cv::MARKER_TILTED_CROSS, 8, 2);
          last = p;
          break;
        }
        if (!std::isnan(last.x)) cv::line(m, last, p, colours[s % 4], 1, cv::LINE_AA);
        last = p;
      }
    }
  for (size_t i = 0; i < ref.markers.size(); ++i)
    cv::circle(m, ref.markers[i].pixel, 5, ref.roles.rigid[i] ? cv::Scalar(0, 255, 0) : cv::Scalar(255, 160, 0), 1);
  if (Status s = Write("markers.png", m); !s) return s;
  cv::Mat c = Bgr(GreyOf(ref.image));
  cv::Mat1b edge;
  cv::morphologyEx(crop, edge, cv::MORPH_GRADIENT, cv::Mat());
  c.setTo(cv::Scalar(0, 0, 255), edge);
  return Write("crop.png", c);
}

}  // namespace articula::cli
