#include "clients/cli/ground_truth_writer.h"

#include <unistd.h>

#include <cmath>
#include <filesystem>

#include "pipeline/core/json_string.h"
#include "pipeline/io/atomic_file.h"
#include "pipeline/io/npy.h"
#include "pipeline/io/pcd.h"

namespace articula::cli {

namespace fs = std::filesystem;

namespace {

std::string Index(uint64_t i) {
  char name[32];
  std::snprintf(name, sizeof name, "%06llu", static_cast<unsigned long long>(i));
  return name;
}

}  // namespace

Expected<std::unique_ptr<GroundTruthWriter>> GroundTruthWriter::Create(const std::string& dir) {
  std::error_code ec;
  if (fs::exists(dir, ec) && !(fs::is_directory(dir, ec) && fs::is_empty(dir, ec)))
    return Status::Error(dir + ": ground-truth directory exists and is not empty (remove it or choose another)");
  std::unique_ptr<GroundTruthWriter> w(new GroundTruthWriter());
  w->dir_ = dir;
  fs::path target(dir);
  if (target.filename().empty()) target = target.parent_path();
  std::string scratch_name = ".";
  scratch_name += target.filename().string();
  scratch_name += ".partial-";
  scratch_name += std::to_string(::getpid());
  w->scratch_ = (target.parent_path() / scratch_name).string();
  fs::remove_all(w->scratch_, ec);
  fs::create_directories(w->scratch_, ec);
  if (ec) return Status::Error(w->scratch_ + ": cannot create directory (" + ec.message() + ")");
  w->frames_ = std::fopen((fs::path(w->scratch_) / "frames.csv").c_str(), "w");
  w->markers_ = std::fopen((fs::path(w->scratch_) / "markers.csv").c_str(), "w");
  if (!w->frames_ || !w->markers_) return Status::Error(w->scratch_ + ": cannot create the truth tables");
  std::fprintf(w->frames_,
               "frame,time_s,jaw_open_mm,lip_round,lip_spread,lip_closure,tongue_up,lip_aperture_mm,blink,"
               "tx_mm,ty_mm,tz_mm,rx_deg,ry_deg,rz_deg\n");
  std::fprintf(w->markers_, "frame,marker,x_mm,y_mm,z_mm,u_px,v_px,visible\n");
  return w;
}

GroundTruthWriter::~GroundTruthWriter() {
  if (frames_) std::fclose(frames_);
  if (markers_) std::fclose(markers_);
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(scratch_, ec);
  }
}

Status GroundTruthWriter::Write(const sim::GroupTruth& t, const sim::HeadModel& head, bool arrays) {
  if (arrays) {
    const fs::path dir(scratch_);
    const std::string stem = Index(t.group);
    const sim::GroundTruth& gt = t.truth.truth;
    DepthField depth;
    depth.points_mm = gt.points_mm;
    depth.valid = cv::Mat1b(gt.points_mm.size(), uint8_t{255});
    t.truth.albedo.convertTo(depth.texture, CV_8U, 255.0);
    if (Status s = io::WritePcd(depth, (dir / (stem + ".pcd")).string()); !s) return s;
    if (Status s = io::WriteNpy(t.truth.surface_xy, (dir / (stem + "_surface.npy")).string()); !s) return s;
    cv::Mat3b labels;
    cv::merge(std::vector<cv::Mat>{t.truth.material, gt.lit, gt.edge}, labels);
    if (Status s = io::WriteNpy(labels, (dir / (stem + "_labels.npy")).string()); !s) return s;
    ++arrays_;
  }
  const auto& a = t.pose.head.articulation;
  std::fprintf(frames_, "%llu,%.6f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.5f,%.5f,%.5f\n",
               static_cast<unsigned long long>(t.group), t.time_ns * 1e-9, a.jaw_open_mm, a.lip_round, a.lip_spread,
               a.lip_closure, a.tongue_up, head.Mouth(t.pose.head).aperture_mm(), t.pose.head.blink,
               t.pose.cam_from_head_translation_mm[0], t.pose.cam_from_head_translation_mm[1],
               t.pose.cam_from_head_translation_mm[2], t.pose.rotation_deg[0], t.pose.rotation_deg[1],
               t.pose.rotation_deg[2]);
  for (size_t i = 0; i < t.markers.size(); ++i) {
    const sim::MarkerTruth& m = t.markers[i];
    std::fprintf(markers_, "%llu,%zu,%.4f,%.4f,%.4f,%.3f,%.3f,%d\n", static_cast<unsigned long long>(t.group), i,
                 m.point_mm[0], m.point_mm[1], m.point_mm[2], m.pixel.x, m.pixel.y, m.visible ? 1 : 0);
  }
  if (std::ferror(frames_) || std::ferror(markers_)) return Status::Error(scratch_ + ": write failed");
  ++written_;
  return Status::Ok();
}

Status GroundTruthWriter::Commit(const std::vector<speech::Phone>& phones, const std::string& session,
                                 const std::string& codec, int pattern_count, double frame_rate_hz) {
  const fs::path dir(scratch_);
  const bool ok = std::fclose(frames_) == 0 && std::fclose(markers_) == 0;
  frames_ = markers_ = nullptr;
  if (!ok) return Status::Error(scratch_ + ": write failed");
  std::string csv = "phone,start_s,end_s\n";
  for (const speech::Phone& p : phones) {
    char line[96];
    std::snprintf(line, sizeof line, ",%.4f,%.4f\n", p.start_s, p.end_s);
    csv += p.name;
    csv += line;
  }
  if (Status s = io::WriteFileAtomically((dir / "phones.csv").string(), csv); !s) return s;
  std::string json = "{\n";
  json += "  \"session\": " + JsonString(fs::path(session).filename().string()) + ",\n";
  json += "  \"codec\": " + JsonString(codec) + ",\n";
  json += "  \"patterns_per_frame\": " + std::to_string(pattern_count) + ",\n";
  char rate[32];
  std::snprintf(rate, sizeof rate, "%.6g", frame_rate_hz);
  json += "  \"camera_rate_hz\": ";
  json += rate;
  json += ",\n";
  json += "  \"frames\": " + std::to_string(written_) + ",\n";
  json += "  \"array_frames\": " + std::to_string(arrays_) + ",\n";
  json += "  \"frames_note\": \"frames.csv and markers.csv hold every 3D frame; the per-pixel files (.pcd, .npy) exist for every Nth (--truth-every)\",\n";
  json += "  \"time\": \"each 3D frame's truth is at the exposure of its middle camera frame (pattern "
          + std::to_string(pattern_count / 2) + ")\",\n";
  json += "  \"depth\": \"NNNNNN.pcd: organized x y z (mm, camera frame, pinhole grid of Kc), intensity = albedo * 255\",\n";
  json += "  \"surface\": \"NNNNNN_surface.npy: float32 (H, W, 2), material coordinates on the neutral face (mm), NaN off skin and lips\",\n";
  json += "  \"labels\": \"NNNNNN_labels.npy: uint8 (H, W, 3): material (0 wall, 1 skin, 2 lip, 3 marker, 4 eye, 5 iris, 6 teeth, 7 tongue, 8 cavity), lit (255), edge (255)\",\n";
  json += "  \"tables\": [\"frames.csv\", \"markers.csv\", \"phones.csv\"]\n}\n";
  if (Status s = io::WriteFileAtomically((dir / "truth.json").string(), json); !s) return s;
  std::error_code ec;
  if (fs::exists(dir_, ec)) fs::remove(dir_, ec);  // empty, checked at Create
  fs::rename(scratch_, dir_, ec);
  if (ec) return Status::Error(dir_ + ": cannot move the ground truth into place (" + ec.message() + ")");
  committed_ = true;
  return Status::Ok();
}

}  // namespace articula::cli
