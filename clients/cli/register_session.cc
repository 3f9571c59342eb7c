#include "clients/cli/register_session.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>

#include "clients/cli/register_preview.h"
#include "pipeline/reconstruct/session_depth.h"
#include "pipeline/io/atomic_file.h"
#include "pipeline/io/mcap_writer.h"
#include "pipeline/io/proto_schema.h"
#include "pipeline/io/session.h"
#include "pipeline/register/registration_proto.h"
#include "pipeline/register/sequence_registrar.h"

namespace articula::cli {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
// Log time between the last message of one session and the first of the next.
constexpr uint64_t kSessionGapNs = 1'000'000'000;

// The reference frame of its session, reconstructed.
Expected<DepthField> ReadFrame(const std::string& path, const io::RigDescription& rig, int64_t frame) {
  auto depth = reconstruct::ReadDepthFrame(path, rig, Triangulator::Options(), static_cast<uint64_t>(frame));
  if (!depth) return Status::Error("--reference: " + depth.message());
  return depth;
}

}  // namespace

Status SameRig(const std::string& path, const io::RigDescription& rig, const std::string& ref_path,
               const io::RigDescription& ref) {
  const Calibration& a = rig.calibration;
  const Calibration& b = ref.calibration;
  std::string what;
  if (rig.rig_id != ref.rig_id) what = "rig id '" + rig.rig_id + "', the reference's '" + ref.rig_id + "'";
  else if (a.camera_size != b.camera_size) what = "its camera size differs";
  else if (cv::norm(a.camera_matrix - b.camera_matrix) > 1e-9) what = "its camera matrix differs";
  else if (a.camera_distortion != b.camera_distortion) what = "its camera distortion differs";
  if (what.empty()) return Status::Ok();
  return Status::Error(path + ": recorded on another rig than the reference session " + ref_path + " (" + what +
                       "); registration needs one rig");
}

Status ParseReference(const std::string& r, RegisterJob* job) {
  const size_t colon = r.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == r.size())
    return Status::Error("--reference " + r + ": expected SESSION:FRAME");
  job->reference_session = r.substr(0, colon);
  try {
    size_t used = 0;
    job->reference_frame = std::stoll(r.substr(colon + 1), &used);
    if (used != r.size() - colon - 1) throw std::invalid_argument(r);
  } catch (const std::exception&) {
    return Status::Error("--reference " + r + ": the frame must be a whole number");
  }
  return Status::Ok();
}

Expected<RegisterSummary> RegisterSessions(const RegisterJob& job) {
  const auto t_start = Clock::now();
  if (job.sessions.empty()) return Status::Error("no sessions given");
  if (fs::path(job.output).extension() != ".mcap") return Status::Error("-o " + job.output + ": expected a .mcap file");
  if (job.reference_frame < 0) return Status::Error("--reference: the frame index must not be negative");
  std::string error;
  if (!job.options.IsValid(&error)) return Status::Error(error);
  const std::string ref_path = job.reference_session.empty() ? job.sessions.front() : job.reference_session;
  auto ref_rig = reconstruct::ReadRig(ref_path);
  if (!ref_rig) return ref_rig.status();
  std::vector<io::RigDescription> rigs;
  for (const auto& s : job.sessions) {
    auto rig = reconstruct::ReadRig(s);
    if (!rig) return rig.status();
    if (Status st = SameRig(s, *rig, ref_path, *ref_rig); !st) return st;
    rigs.push_back(std::move(*rig));
  }

  // The reference face.
  auto ref_depth = ReadFrame(ref_path, *ref_rig, job.reference_frame);
  if (!ref_depth) return ref_depth.status();
  auto reference = reg::MakeReference(*ref_depth, ref_rig->calibration.camera_matrix, job.options);
  if (!reference)
    return Status::Error(ref_path + " 3D frame " + std::to_string(job.reference_frame) + ": " + reference.message());
  const reg::ReferenceFace& ref = *reference;
  if (!job.quiet)
    std::fprintf(stderr, "articula register: reference %s frame %lld: %zu markers (%d rigid, %d around the mouth), %zu vertices\n",
                 ref_path.c_str(), static_cast<long long>(job.reference_frame), ref.markers.size(), ref.roles.rigid_count,
                 ref.roles.mouth_count, ref.vertex_cells.size());

  // The output appears whole or not at all.
  io::AtomicFile out_file(job.output);
  auto writer = io::mcap::Writer::Open(out_file.temp_path(), io::SessionWriterOptions());
  if (!writer) return Status::Error(job.output + ": " + writer.message());
  auto ch_ref = io::AddProtobufChannel<proto::RegistrationReference>(writer->get(), "/registration/reference");
  auto ch_frame = io::AddProtobufChannel<proto::RegisteredFrame>(writer->get(), "/registration/frame");
  auto ch_crop = io::AddProtobufChannel<proto::RegistrationCrop>(writer->get(), "/registration/crop");
  if (!ch_ref || !ch_frame || !ch_crop) return Status::Error(job.output + ": cannot add the registration channels");
  std::map<std::string, std::string> meta = {{"reference_session", ref_path},
                                             {"reference_frame", std::to_string(job.reference_frame)},
                                             {"sessions", std::to_string(job.sessions.size())}};
  for (size_t i = 0; i < job.sessions.size(); ++i) meta["session." + std::to_string(i)] = job.sessions[i];
  if (Status s = (*writer)->WriteMetadata({"articula.registration", meta}); !s) return s;
  {
    const std::string bytes = reg::ReferenceToProto(ref, job.options, ref_path, static_cast<uint64_t>(job.reference_frame))
                                  .SerializeAsString();
    if (Status s = (*writer)->WriteMessage(*ch_ref, 0, 0, 0, bytes); !s) return s;
  }

  std::optional<Preview> preview;
  if (!job.preview_dir.empty()) {
    auto p = Preview::Create(job.preview_dir, ref);
    if (!p) return p.status();
    preview.emplace(std::move(*p));
  }

  RegisterSummary summary;
  summary.vertices = ref.vertex_cells.size();
  cv::Mat1b crop = ref.image.valid.clone();
  uint32_t sequence = 0;
  double valid_sum = 0;
  // The reference goes first at log time 0, each session's frames after it
  // (and after the sessions before), the crop last.
  uint64_t session_base = kSessionGapNs, log_time = 0;
  reg::FrameRegistration reg;
  for (size_t si = 0; si < job.sessions.size(); ++si) {
    const std::string& path = job.sessions[si];
    SessionRegistered done;
    done.session = path;
    reg::SequenceRegistrar registrar(ref, job.options);
    const auto t_session = Clock::now();
    bool have_first = false;
    int64_t first_time_ns = 0;
    auto stats = reconstruct::ForEachDepthField(
        path, rigs[si], Triangulator::Options(), nullptr, [&](const reconstruct::DepthFrame& f, bool*) -> Status {
          ++done.frames;
          const DepthField& depth = *f.depth;
          if (!have_first) {
            first_time_ns = f.id.sensor_time_ns;
            have_first = true;
          }
          // Log time: the session's own camera time after the sessions
          // before it, so file order and log-time order agree.
          log_time = session_base + static_cast<uint64_t>(std::max<int64_t>(0, f.id.sensor_time_ns - first_time_ns));
          const Status s = registrar.Register(depth, &reg);
          done.reacquired = registrar.reacquired();
          if (!s) {
            ++done.failed;
            if (done.first_failure.empty())
              done.first_failure = "3D frame " + std::to_string(f.id.index) + ": " + s.message();
            return Status::Ok();  // reported, not fatal: the next frame may register
          }
          ++done.registered;
          cv::bitwise_and(crop, reg.image.valid, crop);
          valid_sum += static_cast<double>(reg.valid_vertices) / static_cast<double>(std::max<size_t>(1, summary.vertices));
          summary.mean_ms = {summary.mean_ms.track_ms + reg.times.track_ms, summary.mean_ms.rigid_ms + reg.times.rigid_ms,
                             summary.mean_ms.preprocess_ms + reg.times.preprocess_ms,
                             summary.mean_ms.map_ms + reg.times.map_ms, summary.mean_ms.flow_ms + reg.times.flow_ms,
                             summary.mean_ms.sample_ms + reg.times.sample_ms};
          const std::string bytes =
              reg::FrameToProto(ref, reg, static_cast<uint32_t>(si), f.id, false).SerializeAsString();
          if (Status w = (*writer)->WriteMessage(*ch_frame, sequence++, log_time, log_time, bytes); !w) return w;
          if (preview) {
            preview->Track(si, reg);
            if (f.id.index % static_cast<uint64_t>(job.preview_every) == 0)
              if (Status p = preview->Frame(si, f.id.index, depth, reg); !p) return p;
          }
          if (!job.quiet && done.registered % 25 == 0) {
            const double s_elapsed = std::chrono::duration<double>(Clock::now() - t_session).count();
            std::fprintf(stderr,
                         "articula register: session %zu/%zu, 3D frame %llu, %.1f frames/s, %d of %zu vertices "
                         "placed, %llu failed\n",
                         si + 1, job.sessions.size(), static_cast<unsigned long long>(f.id.index),
                         static_cast<double>(done.frames) / s_elapsed,
                         reg.valid_vertices, summary.vertices, static_cast<unsigned long long>(done.failed));
          }
          return Status::Ok();
        });
    if (!stats) return Status::Error(path + ": " + stats.message());
    if (done.frames == 0) return Status::Error(path + ": session has no complete 3D frames");
    if (done.registered == 0)
      return Status::Error(path + ": no 3D frame registered (" + done.first_failure + ")");
    session_base = log_time + kSessionGapNs;
    summary.registered += done.registered;
    summary.failed += done.failed;
    summary.sessions.push_back(done);
  }
  const auto crop_msg = reg::CropToProto(ref, crop, static_cast<uint32_t>(summary.registered));
  summary.vertices_in_crop = crop_msg.vertices_in_crop();
  const uint64_t crop_time = log_time + kSessionGapNs;
  if (Status s = (*writer)->WriteMessage(*ch_crop, 0, crop_time, crop_time, crop_msg.SerializeAsString()); !s) return s;
  if (Status s = (*writer)->Close(); !s) return Status::Error(job.output + ": " + s.message());
  if (preview)
    if (Status s = preview->Finish(crop); !s) return s;
  if (Status s = out_file.Commit(); !s) return s;
  const double n = static_cast<double>(summary.registered);
  summary.valid_vertex_fraction = valid_sum / n;
  summary.mean_ms = {summary.mean_ms.track_ms / n, summary.mean_ms.rigid_ms / n, summary.mean_ms.preprocess_ms / n,
                     summary.mean_ms.map_ms / n, summary.mean_ms.flow_ms / n, summary.mean_ms.sample_ms / n};
  summary.wall_ms = std::chrono::duration<double, std::milli>(Clock::now() - t_start).count();
  return summary;
}

}  // namespace articula::cli
