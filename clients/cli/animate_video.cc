#include "clients/cli/animate_video.h"

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>

#include <opencv2/imgproc.hpp>

#include "pipeline/io/mesh_picture.h"

namespace articula::cli {

namespace {

std::string Quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

}  // namespace

Status WriteAnimationVideo(const model::VisemeSpace& space, const Eigen::MatrixXf& path, double fps,
                           const speech::Alignment& alignment, const std::string& wav, const std::string& mp4) {
  if (std::system("command -v ffmpeg >/dev/null 2>&1") != 0)
    return Status::Error("--video " + mp4 + ": needs Debian's ffmpeg (apt-get install ffmpeg)");
  io::MeshView view;
  view.width = 480;
  view.height = 560;
  view.box_mm = io::MeshBox(model::FacePointsAt(space, Eigen::VectorXf::Zero(space.components())));
  constexpr int kBand = 40;  // the caption under the face
  const int width = view.width, height = view.height + kBand;
  char size[32], rate[32];
  std::snprintf(size, sizeof size, "%dx%d", width, height);
  std::snprintf(rate, sizeof rate, "%.6g", fps);
  const std::string log = mp4 + ".log";
  const std::string cmd = std::string("ffmpeg -y -loglevel error -f rawvideo -pix_fmt bgr24 -s ") + size + " -r " + rate +
                          " -i - -i " + Quoted(wav) +
                          " -c:v libx264 -pix_fmt yuv420p -preset veryfast -c:a aac -shortest " + Quoted(mp4) +
                          " 2>" + Quoted(log);
  FILE* pipe = popen(cmd.c_str(), "w");
  if (pipe == nullptr) return Status::Error("--video " + mp4 + ": cannot start ffmpeg");
  bool written = true;
  for (Eigen::Index f = 0; f < path.cols() && written; ++f) {
    const std::vector<cv::Vec3f> face = model::FacePointsAt(space, path.col(f));
    cv::Mat3b frame(height, width, io::kMeshBackground);
    io::RenderMesh(face, space.faces, view).copyTo(frame(cv::Rect(0, 0, view.width, view.height)));
    const double t = (static_cast<double>(f) + 0.5) / fps;
    const speech::AlignedPhone* p = alignment.PhoneAt(t);
    char caption[64];
    std::snprintf(caption, sizeof caption, "%.2f s  %s", t, p ? p->phone.c_str() : "");
    cv::putText(frame, caption, {16, view.height + 28}, cv::FONT_HERSHEY_SIMPLEX, 0.8, cv::Scalar(235, 235, 235), 2,
                cv::LINE_AA);
    written = std::fwrite(frame.data, 1, frame.total() * 3, pipe) == frame.total() * 3;
  }
  const int status = pclose(pipe);
  std::FILE* l = std::fopen(log.c_str(), "r");
  char first[256] = "";
  if (l != nullptr) {
    if (std::fgets(first, sizeof first, l) == nullptr) first[0] = '\0';
    std::fclose(l);
  }
  std::remove(log.c_str());
  if (!written || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::string reason(first);
    while (!reason.empty() && (reason.back() == '\n' || reason.back() == '\r')) reason.pop_back();
    return Status::Error("--video " + mp4 + ": ffmpeg failed" + (reason.empty() ? "" : ": " + reason));
  }
  return Status::Ok();
}

}  // namespace articula::cli
