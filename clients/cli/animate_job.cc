#include "clients/cli/animate_job.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "clients/cli/animate_video.h"
#include "pipeline/model/space_gltf.h"
#include "pipeline/io/atomic_file.h"
#include "pipeline/io/mesh_picture.h"
#include "pipeline/io/ply.h"
#include "pipeline/io/wav_io.h"
#include "pipeline/model/viseme_space_file.h"
#include "pipeline/speech/resample.h"
#include "pipeline/speech/text_words.h"
#include "pipeline/synth/animation.h"

namespace articula::cli {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

bool IsDirectoryOutput(const std::string& o) { return !o.empty() && (o.back() == '/' || fs::is_directory(o)); }

// "DIR/" as the directory's own path (no trailing separator).
fs::path DirectoryOf(const std::string& o) {
  fs::path p = fs::path(o).lexically_normal();
  return p.filename().empty() ? p.parent_path() : p;
}

Status CheckOutputs(const AnimateJob& job) {
  if (job.outputs.empty()) return Status::Error("missing -o OUT.glb (or -o DIR/ for a PLY per frame)");
  for (const std::string& o : job.outputs) {
    const fs::path p(o);
    if (IsDirectoryOutput(o)) {
      if (fs::is_directory(o) && !fs::is_empty(o)) return Status::Error("-o " + o + ": the directory is not empty");
      const fs::path parent = DirectoryOf(o).parent_path();
      if (!parent.empty() && !fs::is_directory(parent) && !fs::is_directory(o))
        return Status::Error("-o " + o + ": directory " + parent.string() + " does not exist");
      continue;
    }
    if (p.extension() != ".glb") return Status::Error("-o " + o + ": expected a .glb file or a directory ending in /");
    if (!p.parent_path().empty() && !fs::is_directory(p.parent_path()))
      return Status::Error("-o " + o + ": directory " + p.parent_path().string() + " does not exist");
  }
  if (!job.video.empty()) {
    const fs::path p(job.video);
    if (p.extension() != ".mp4") return Status::Error("--video " + job.video + ": expected a .mp4 path");
    if (!p.parent_path().empty() && !fs::is_directory(p.parent_path()))
      return Status::Error("--video " + job.video + ": directory " + p.parent_path().string() + " does not exist");
  }
  if (!job.picture.empty()) {
    const fs::path p(job.picture);
    if (p.extension() != ".png") return Status::Error("--picture " + job.picture + ": expected a .png path");
    if (!p.parent_path().empty() && !fs::is_directory(p.parent_path()))
      return Status::Error("--picture " + job.picture + ": directory " + p.parent_path().string() + " does not exist");
  }
  return Status::Ok();
}

// The synthesized lip gap over time (the space's lip vertices), the 1 mm
// line the closure measure uses, and the phone tier under it with /p b m/
// shaded: where the lips must close, and whether they do.
cv::Mat3b LipGapPlot(const std::vector<double>& gap, const Eigen::MatrixXf& path, double fps,
                     const speech::Alignment& alignment, int width) {
  const int plot_h = 180, tier_h = 34, left = 60, right = 20, top = 28;
  cv::Mat3b img(top + plot_h + tier_h + 30, width, cv::Vec3b(255, 255, 255));
  double top_mm = 2;
  for (double g : gap) top_mm = std::max(top_mm, g);
  top_mm = std::ceil(top_mm);
  const double duration = std::max(alignment.duration_s, static_cast<double>(path.cols()) / fps);
  const int w = width - left - right;
  const auto x_of = [&](double t) { return left + static_cast<int>(std::lround(t / duration * w)); };
  const auto y_of = [&](double mm) {
    return top + plot_h - static_cast<int>(std::lround(std::clamp(mm, 0.0, top_mm) / top_mm * plot_h));
  };
  const cv::Scalar ink(40, 40, 40), grid(210, 210, 210), shade(215, 215, 255), line(160, 60, 20);
  for (const speech::AlignedPhone& p : alignment.phones)
    if (p.phone == "P" || p.phone == "B" || p.phone == "M")
      cv::rectangle(img, cv::Point(x_of(p.start_s), top), cv::Point(x_of(p.end_s), top + plot_h + tier_h), shade,
                    cv::FILLED);
  for (int mm = 0; mm <= static_cast<int>(top_mm); ++mm) {
    cv::line(img, {left, y_of(mm)}, {left + w, y_of(mm)}, mm == 1 ? cv::Scalar(60, 60, 200) : grid, 1);
    cv::putText(img, std::to_string(mm), {left - 22, y_of(mm) + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.45, ink, 1,
                cv::LINE_AA);
  }
  std::vector<cv::Point> pts;
  for (size_t f = 0; f < gap.size(); ++f) pts.emplace_back(x_of((static_cast<double>(f) + 0.5) / fps), y_of(gap[f]));
  if (pts.size() > 1) cv::polylines(img, pts, false, line, 2, cv::LINE_AA);
  cv::putText(img, "lip gap (mm), synthesized; red line: 1 mm, closed below; shaded: /p b m/", {left, top - 10},
              cv::FONT_HERSHEY_SIMPLEX, 0.5, ink, 1, cv::LINE_AA);
  // The phone tier.
  const int ty = top + plot_h;
  cv::rectangle(img, cv::Point(left, ty), cv::Point(left + w, ty + tier_h), ink, 1);
  for (const speech::AlignedPhone& p : alignment.phones) {
    cv::line(img, {x_of(p.start_s), ty}, {x_of(p.start_s), ty + tier_h}, ink, 1);
    if (p.phone == "SIL") continue;
    const cv::Size size = cv::getTextSize(p.phone, cv::FONT_HERSHEY_SIMPLEX, 0.45, 1, nullptr);
    if (size.width + 2 < x_of(p.end_s) - x_of(p.start_s))  // a label that fits its phone
      cv::putText(img, p.phone, {(x_of(p.start_s) + x_of(p.end_s) - size.width) / 2, ty + tier_h / 2 + 5},
                  cv::FONT_HERSHEY_SIMPLEX, 0.45, ink, 1, cv::LINE_AA);
  }
  char axis[64];
  std::snprintf(axis, sizeof axis, "time (s), 0 - %.2f", duration);
  cv::putText(img, axis, {left, ty + tier_h + 22}, cv::FONT_HERSHEY_SIMPLEX, 0.45, ink, 1, cv::LINE_AA);
  return img;
}

// A strip of frames, a few a second, each captioned with its time and phone,
// over the lip gap plot.
cv::Mat3b Strip(const model::VisemeSpace& space, const Eigen::MatrixXf& path, const std::vector<double>& gaps,
                double fps, const speech::Alignment& alignment) {
  io::MeshView view;
  view.width = 180;
  view.height = 204;
  const cv::Rect2d face = io::MeshBox(model::FacePointsAt(space, Eigen::VectorXf::Zero(space.components())));
  // The lower face, where speech shows.
  view.box_mm = cv::Rect2d(face.x, face.y + 0.45 * face.height, face.width, 0.55 * face.height);
  const int step = std::max(1, static_cast<int>(std::lround(fps / 8)));
  std::vector<cv::Mat3b> tiles;
  std::vector<std::string> captions;
  for (Eigen::Index f = 0; f < path.cols() && tiles.size() < 60; f += step) {
    tiles.push_back(io::RenderMesh(model::FacePointsAt(space, path.col(f)), space.faces, view));
    const double t = (static_cast<double>(f) + 0.5) / fps;
    const speech::AlignedPhone* p = alignment.PhoneAt(t);
    char cap[48];
    std::snprintf(cap, sizeof cap, "%.2f s %s", t, p ? p->phone.c_str() : "");
    captions.push_back(cap);
  }
  cv::Mat3b strip = io::Gallery(tiles, captions, 10);
  if (gaps.empty() || strip.empty()) return strip;
  const int width = std::max(strip.cols, 720);
  if (strip.cols < width)
    cv::copyMakeBorder(strip, strip, 0, 0, 0, width - strip.cols, cv::BORDER_CONSTANT, strip(0, 0));
  cv::Mat3b out;
  cv::vconcat(strip, LipGapPlot(gaps, path, fps, alignment, width), out);
  return out;
}

}  // namespace

Expected<AnimateSummary> RunAnimate(const AnimateJob& job) {
  if (Status s = CheckOutputs(job); !s) return s;
  auto method = synth::MethodNamed(job.method);
  if (!method) return method.status();
  std::string error;
  if (!job.trajectory.IsValid(&error)) return Status::Error(error);
  if (!(job.fps > 0 && job.fps <= 100)) return Status::Error("--fps: expected a rate in (0, 100] frames per second");
  if (job.text.empty()) return Status::Error("no text: give --text \"...\" or --text-file FILE");
  if (auto words = speech::SplitWords(job.text); !words) {
    std::string m = words.message();
    if (m.rfind("text: ", 0) == 0) m = m.substr(6);
    return Status::Error(job.text_source + ": " + m);
  }
  const auto say = [&](const std::string& line) {
    if (!job.quiet) std::fprintf(stderr, "[animate] %s\n", line.c_str());
  };
  auto space = model::ReadVisemeSpace(job.space);
  if (!space) return Status::Error("--space " + space.message());
  auto audio = io::ReadAudio(job.audio);
  if (!audio) return audio.status();
  auto mono = speech::ToMono(*audio);
  if (!mono) return Status::Error(job.audio + ": " + mono.message());
  AnimateSummary summary;
  summary.audio_s = static_cast<double>(mono->size()) / speech::kRecognitionRateHz;

  auto t = Clock::now();
  auto aligner = speech::Aligner::Create(job.aligner);
  if (!aligner) return aligner.status();
  auto alignment = (*aligner)->Align(*mono, job.text);
  if (!alignment) return Status::Error(job.audio + ": " + alignment.message());
  summary.align_s = std::chrono::duration<double>(Clock::now() - t).count();
  for (const speech::AlignedPhone& p : alignment->phones) summary.phones += p.phone == "SIL" ? 0 : 1;
  char line[256];
  std::snprintf(line, sizeof line, "%s: %.2f s of audio, %d phones aligned in %.2f s", job.audio.c_str(),
                summary.audio_s, summary.phones, summary.align_s);
  say(line);

  t = Clock::now();
  auto models = synth::PrepareMethod(*space, *method, job.trajectory, job.dominance);
  if (!models) return Status::Error("--space " + job.space + ": " + models.message());
  if (models->dominance) {
    const synth::DominanceModel& d = *models->dominance;
    std::snprintf(line, sizeof line,
                  "dominance model learned from %d training frames: rate %g/s, closures %g/s and %gx as strong, "
                  "residual %.2f (core means %.2f) in %.0f ms",
                  d.frames, d.rate, d.closure_rate, d.closure_strength, d.rms, d.core_rms,
                  std::chrono::duration<double, std::milli>(Clock::now() - t).count());
    say(line);
    t = Clock::now();
  }
  auto path = synth::AnimatePath(*space, *alignment, *method, job.fps, *models);
  if (!path) return path.status();
  summary.path_ms = std::chrono::duration<double, std::milli>(Clock::now() - t).count();
  summary.frames = static_cast<int>(path->cols());
  std::snprintf(line, sizeof line, "%s path: %d frames at %g fps in %.1f ms", synth::MethodName(*method),
                summary.frames, job.fps, summary.path_ms);
  say(line);
  const std::vector<double> gaps = synth::PathLipGaps(*space, *path);
  if (!gaps.empty())
    for (const speech::AlignedPhone& p : alignment->phones) {
      if (p.phone != "P" && p.phone != "B" && p.phone != "M") continue;
      ++summary.bilabials;
      summary.closed += synth::LeastWithin(gaps, job.fps, p.start_s, p.end_s) <= synth::kClosedGapMm ? 1 : 0;
    }

  // Everything to temporaries first, renamed once all were written.
  t = Clock::now();
  std::vector<io::AtomicFile> files;
  std::vector<std::pair<std::string, std::string>> dirs;  // scratch, target
  const auto cleanup = [&]() {
    std::error_code ec;
    for (const auto& [scratch, target] : dirs) fs::remove_all(scratch, ec);
  };
  for (const std::string& o : job.outputs) {
    if (IsDirectoryOutput(o)) {
      const fs::path target = DirectoryOf(o);
      const std::string scratch = (target.parent_path() / ("." + target.filename().string() + ".partial")).string();
      std::error_code ec;
      fs::remove_all(scratch, ec);
      fs::create_directories(scratch, ec);
      if (ec) {
        cleanup();
        return Status::Error("-o " + o + ": cannot create the directory (" + ec.message() + ")");
      }
      dirs.emplace_back(scratch, target.string());
      Mesh mesh;
      for (size_t i = 0; i + 2 < space->faces.size(); i += 3)
        mesh.faces.emplace_back(space->faces[i], space->faces[i + 1], space->faces[i + 2]);
      for (Eigen::Index f = 0; f < path->cols(); ++f) {
        mesh.vertices_mm = model::FaceAt(*space, path->col(f));
        char name[32];
        std::snprintf(name, sizeof name, "%06lld.ply", static_cast<long long>(f));
        if (Status s = io::WritePly(mesh, (fs::path(scratch) / name).string()); !s) {
          cleanup();
          return s;
        }
      }
      continue;
    }
    files.emplace_back(o);
    if (Status s = model::WriteAnimatedGltf(*space, *path, job.fps, files.back().temp_path()); !s) {
      cleanup();
      return Status::Error("-o " + o + ": " + s.message());
    }
    files.emplace_back(fs::path(o).replace_extension(".wav").string());
    if (Status s = io::WriteWav(*audio, files.back().temp_path()); !s) {
      cleanup();
      return s;
    }
  }
  if (!job.picture.empty()) {
    files.emplace_back(job.picture);
    if (!cv::imwrite(files.back().temp_path(), Strip(*space, *path, gaps, job.fps, *alignment))) {
      cleanup();
      return Status::Error("--picture " + job.picture + ": cannot write the picture");
    }
  }
  if (!job.video.empty()) {
    io::AtomicFile wav(fs::path(job.video).replace_extension(".wav").string());  // never committed: ffmpeg's input
    if (Status s = io::WriteWav(*audio, wav.temp_path()); !s) {
      cleanup();
      return s;
    }
    files.emplace_back(job.video);
    if (Status s = WriteAnimationVideo(*space, *path, job.fps, *alignment, wav.temp_path(), files.back().temp_path()); !s) {
      cleanup();
      return s;
    }
  }
  for (io::AtomicFile& f : files) {
    if (Status s = f.Commit(); !s) {
      cleanup();
      return s;
    }
    summary.written.push_back(f.target());
  }
  for (const auto& [scratch, target] : dirs) {
    std::error_code ec;
    if (fs::is_directory(target)) fs::remove(target, ec);  // empty, checked above
    fs::rename(scratch, target, ec);
    if (ec) {
      cleanup();
      return Status::Error("-o " + target + ": cannot rename into place (" + ec.message() + ")");
    }
    summary.written.push_back(target + "/");
  }
  summary.write_s = std::chrono::duration<double>(Clock::now() - t).count();
  return summary;
}

}  // namespace articula::cli
