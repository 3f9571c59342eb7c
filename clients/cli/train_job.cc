#include "clients/cli/train_job.h"

#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <set>

#include "clients/cli/register_session.h"
#include "pipeline/model/space_gltf.h"
#include "clients/cli/space_pictures.h"
#include "pipeline/model/viseme_space_file.h"
#include "pipeline/reconstruct/session_depth.h"
#include "pipeline/reconstruct/session_labels.h"
#include "pipeline/register/registered_file.h"
#include "pipeline/speech/viseme_table.h"

namespace articula::cli {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

Status CheckOutput(const std::string& path, const std::string& flag, const std::string& ext) {
  if (fs::path(path).extension() != ext) return Status::Error(flag + " " + path + ": expected a " + ext + " file");
  const fs::path dir = fs::path(path).parent_path();
  if (!dir.empty() && !fs::is_directory(dir))
    return Status::Error(flag + " " + path + ": directory " + dir.string() + " does not exist");
  return Status::Ok();
}

// The same file, however it was named.
bool SameFile(const std::string& a, const std::string& b) {
  std::error_code ec;
  if (fs::equivalent(a, b, ec)) return true;
  return a == b;
}

// A file removed when the job ends, however it ends.
struct ScratchFile {
  std::string path;
  ~ScratchFile() {
    std::error_code ec;
    if (!path.empty()) fs::remove(path, ec);
  }
};

std::string UtcNow() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

}  // namespace

Expected<TrainSummary> RunTrain(const TrainJob& job) {
  const auto t_start = Clock::now();
  if (job.sessions.empty()) return Status::Error("no sessions given");
  if (job.output.empty()) return Status::Error("missing -o SPACE.mcap");
  if (Status s = CheckOutput(job.output, "-o", ".mcap"); !s) return s;
  if (!job.gltf.empty())
    if (Status s = CheckOutput(job.gltf, "--gltf", ".glb"); !s) return s;
  if (!job.pictures_dir.empty() && fs::exists(job.pictures_dir) && !fs::is_directory(job.pictures_dir))
    return Status::Error("--pictures " + job.pictures_dir + ": exists and is not a directory");
  std::string error;
  if (!job.options.IsValid(&error)) return Status::Error(error);
  if (!job.registration.IsValid(&error)) return Status::Error(error);
  if (job.reference_frame < 0) return Status::Error("--reference: the frame index must not be negative");
  if (job.options.weights != "mouth" && job.options.weights != "none" && !fs::is_regular_file(job.options.weights))
    return Status::Error("--weights " + job.options.weights + ": expected mouth, none or a weight file");
  auto visemes = speech::VisemeTable::Load(job.visemes);
  if (!visemes) return visemes.status();
  const auto say = [&](const char* fmt, auto... a) {
    if (job.quiet) return;
    std::fprintf(stderr, "[train] ");
    std::fprintf(stderr, fmt, a...);
    std::fprintf(stderr, "\n");
  };

  // One rig: every session against the reference's.
  const std::string ref_path = job.reference_session.empty() ? job.sessions.front() : job.reference_session;
  auto ref_rig = reconstruct::ReadRig(ref_path);
  if (!ref_rig) return ref_rig.status();
  for (const std::string& s : job.sessions) {
    auto rig = reconstruct::ReadRig(s);
    if (!rig) return rig.status();
    if (Status st = SameRig(s, *rig, ref_path, *ref_rig); !st) return st;
  }

  // Registered files given: each names sessions, which must be among ours.
  std::vector<std::vector<std::string>> registered_sessions;
  for (const std::string& r : job.registered) {
    auto header = reg::ReadRegisteredHeader(r);
    if (!header) return header.status();
    if (!job.reference_session.empty() && (!SameFile(job.reference_session, header->reference.session()) ||
                                           static_cast<uint64_t>(job.reference_frame) != header->reference.frame_index()))
      return Status::Error("--reference " + job.reference_session + ":" + std::to_string(job.reference_frame) + ": " + r +
                           " was registered to " + header->reference.session() + " 3D frame " +
                           std::to_string(header->reference.frame_index()));
    registered_sessions.push_back(reg::RegisteredSessions(header->metadata));
    for (const std::string& s : registered_sessions.back()) {
      bool found = false;
      for (const std::string& g : job.sessions) found = found || SameFile(s, g);
      if (!found)
        return Status::Error("--registered " + r + ": registers session " + s +
                             ", which is not among the sessions given (its audio and transcript label the frames)");
    }
  }

  // Each session's frames labelled with their phones.
  TrainSummary summary;
  auto t = Clock::now();
  auto aligner = speech::Aligner::Create();
  if (!aligner) return aligner.status();
  std::vector<model::SessionLabels> labels(job.sessions.size());
  uint32_t occurrence_base = 0;
  for (size_t i = 0; i < job.sessions.size(); ++i) {
    const std::string& path = job.sessions[i];
    SessionTrained st;
    st.session = path;
    say("aligning %s (%zu/%zu)", path.c_str(), i + 1, job.sessions.size());
    auto l = reconstruct::LabelSession(path, **aligner, *visemes);
    if (!l) return l.status();
    st.has_transcript = l->has_transcript;
    st.frames = l->labels.size();
    st.warnings = l->warnings;
    for (const std::string& p : l->problems) st.warnings.push_back("not aligned: " + p);
    summary.frames += st.frames;
    if (!l->has_transcript) {
      summary.without_transcript += st.frames;
      say("%s: no transcript: its %llu 3D frames are left out", path.c_str(), static_cast<unsigned long long>(st.frames));
    }
    for (size_t f = 0; f < l->labels.size(); ++f) {
      if (!l->in_speech[f]) continue;
      const speech::FrameLabel& fl = l->labels[f];
      const int cls = fl.viseme;
      labels[i][fl.index] = {fl.phone, cls >= 0 ? visemes->ClassName(cls) : fl.phone,
                             occurrence_base + static_cast<uint32_t>(fl.phone_index)};
      ++st.in_speech;
    }
    occurrence_base += static_cast<uint32_t>(l->alignment.phones.size());
    say("%s: %.1f s of audio, %llu of %llu 3D frames inside aligned speech", path.c_str(), l->audio_s,
        static_cast<unsigned long long>(st.in_speech), static_cast<unsigned long long>(st.frames));
    summary.sessions.push_back(std::move(st));
  }
  summary.align_s = Since(t);
  std::vector<std::string> to_register;
  for (const SessionTrained& s : summary.sessions)
    if (s.has_transcript) to_register.push_back(s.session);
  if (to_register.empty()) return Status::Error("no session has a transcript: nothing to label the frames with");

  // Registration, unless registered files were given.
  t = Clock::now();
  ScratchFile scratch;
  std::vector<model::TrainSource> sources;
  const auto index_of = [&](const std::string& s) {
    for (size_t i = 0; i < job.sessions.size(); ++i)
      if (SameFile(s, job.sessions[i])) return static_cast<int>(i);
    return -1;
  };
  if (job.registered.empty()) {
    RegisterJob rj;
    rj.sessions = to_register;
    rj.reference_session = ref_path;
    rj.reference_frame = job.reference_frame;
    rj.options = job.registration;
    rj.quiet = job.quiet;
    scratch.path = job.output + ".registering.mcap";
    rj.output = scratch.path;
    say("registering %zu sessions to %s 3D frame %lld", to_register.size(), ref_path.c_str(),
        static_cast<long long>(job.reference_frame));
    auto r = RegisterSessions(rj);
    if (!r) return r.status();
    model::TrainSource src;
    src.registered = scratch.path;
    for (const std::string& s : to_register) src.session_of.push_back(index_of(s));
    sources.push_back(std::move(src));
  } else {
    for (size_t r = 0; r < job.registered.size(); ++r) {
      model::TrainSource src;
      src.registered = job.registered[r];
      for (const std::string& s : registered_sessions[r]) {
        const int i = index_of(s);
        src.session_of.push_back(summary.sessions[static_cast<size_t>(i)].has_transcript ? i : -1);
      }
      sources.push_back(std::move(src));
    }
  }
  summary.register_s = Since(t);

  // The analysis.
  t = Clock::now();
  std::string last_stage;
  auto space = model::TrainVisemeSpace(sources, labels, job.options, &summary.counts,
                                       [&](const std::string& stage, uint64_t done, uint64_t total) {
                                         if (stage != last_stage || done % 1000 == 0) {
                                           if (total > 0)
                                             say("%s: %llu of %llu", stage.c_str(), static_cast<unsigned long long>(done),
                                                 static_cast<unsigned long long>(total));
                                           else
                                             say("%s: %llu frames read", stage.c_str(), static_cast<unsigned long long>(done));
                                         }
                                         last_stage = stage;
                                       });
  if (!space) return space.status();
  summary.train_s = Since(t);
  for (size_t i = 0; i < summary.sessions.size(); ++i) {
    SessionTrained& s = summary.sessions[i];
    s.registered = summary.counts.registered_per_session[i];
    if (s.has_transcript && s.frames > s.registered) summary.registration_failed += s.frames - s.registered;
  }

  // Provenance.
  space->sessions = job.sessions;
  auto& p = space->provenance;
  p["created"] = UtcNow();
  p["reference_session"] = space->reference.session();
  p["reference_frame"] = std::to_string(space->reference.frame_index());
  p["options.pca_every"] = std::to_string(job.options.pca_every);
  p["options.components"] = std::to_string(job.options.pca.components);
  p["options.weights"] = job.options.weights;
  p["options.texture"] = job.options.texture ? "true" : "false";
  p["options.visemes"] = job.visemes;
  p["frames.total"] = std::to_string(summary.frames);
  p["frames.used"] = std::to_string(summary.counts.used);
  p["frames.pca_samples"] = std::to_string(summary.counts.pca_samples);
  p["rejected.no_transcript"] = std::to_string(summary.without_transcript);
  p["rejected.registration_failed"] = std::to_string(summary.registration_failed);
  p["rejected.outside_speech"] = std::to_string(summary.counts.outside_speech);
  p["rejected.incomplete"] = std::to_string(summary.counts.incomplete);
  for (size_t i = 0; i < job.registered.size(); ++i) p["registered." + std::to_string(i)] = job.registered[i];

  // The glTF and the pictures first, the space last: a failure leaves no space behind.
  t = Clock::now();
  if (!job.gltf.empty()) {
    if (Status s = model::WriteSpaceGltf(*space, job.gltf, job.gltf_components); !s) return s;
    say("wrote %s: the mean face with %d components as morph targets", job.gltf.c_str(),
        std::min(job.gltf_components, space->components()));
  }
  if (!job.pictures_dir.empty()) {
    auto names = WriteSpacePictures(*space, job.pictures_dir);
    if (!names) return names.status();
    summary.pictures = *names;
    say("wrote %zu pictures in %s", names->size(), job.pictures_dir.c_str());
  }
  if (Status s = model::WriteVisemeSpace(*space, job.output); !s) return s;
  summary.write_s = Since(t);
  summary.components = space->components();
  for (Eigen::Index j = 0; j < space->shape.variance.size(); ++j)
    summary.explained += space->shape.variance[j] / space->shape.total_weighted_variance;
  summary.clusters = space->clusters.size();
  summary.shape_vertices = space->shape_vertices();
  summary.wall_s = Since(t_start);
  return summary;
}

}  // namespace articula::cli
