#include "drivers/replay/session_depth.h"

#include <chrono>
#include <optional>

#include "pipeline/codec/codec_factory.h"

namespace articula::drivers {

Expected<io::RigDescription> ReadRig(const std::string& path) {
  auto info = io::ReadSessionHeader(path);
  if (!info) return info.status();
  if (!info->has_rig)
    return Status::Error(path + ": no rig description (expected metadata '" + std::string(io::kRigMetadata) +
                         "' and attachment '" + io::kCalibrationAttachment + "')");
  return info->rig;
}

namespace {

class Reader final : public io::SessionVisitor {
 public:
  Reader(std::unique_ptr<codec::Codec> codec, Triangulator triangulator, const std::function<bool(uint64_t)>& want,
         const DepthCallback& on_frame)
      : codec_(std::move(codec)), triangulator_(std::move(triangulator)), assembler_({codec_->PatternCount()}),
        want_(want), on_frame_(on_frame) {}

  void OnFrame(const CameraFrame& frame) override {
    if (done_) return;
    if (!have_first_) {
      first_sequence_ = frame.sequence;
      have_first_ = true;
    }
    auto group = assembler_.Push(frame);
    if (!group) return;
    const uint64_t index = (group->first_sequence - first_sequence_) / codec_->PatternCount();
    if (want_ && !want_(index)) return;
    const auto t0 = std::chrono::steady_clock::now();
    images_.clear();
    for (const auto& f : group->frames) images_.push_back(f.image);
    if (Status s = codec_->Decode(images_, &decoded_); !s) return Stop(s);
    if (Status s = triangulator_.Triangulate(&decoded_, &depth_); !s) return Stop(s);
    compute_ms_ += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    ++reconstructed_;
    bool stop = false;
    if (Status s = on_frame_({index, group->frames.front().sensor_time_ns, &depth_}, &stop); !s) return Stop(s);
    if (stop) {
      done_ = true;
      cancel_ = true;
    }
  }

  void Finish() {
    if (!done_) assembler_.Finish();
  }
  const Status& status() const { return status_; }
  const std::atomic<bool>* cancel() const { return &cancel_; }
  uint64_t reconstructed() const { return reconstructed_; }
  double compute_ms() const { return compute_ms_; }
  const sync::GroupStats& stats() const { return assembler_.stats(); }

 private:
  void Stop(const Status& s) {
    status_ = s;
    done_ = true;
    cancel_ = true;
  }
  std::unique_ptr<codec::Codec> codec_;
  Triangulator triangulator_;
  sync::GroupAssembler assembler_;
  std::function<bool(uint64_t)> want_;
  DepthCallback on_frame_;
  std::vector<cv::Mat> images_;
  codec::DecodedGroup decoded_;
  DepthField depth_;
  bool have_first_ = false, done_ = false;
  std::atomic<bool> cancel_{false};
  uint64_t first_sequence_ = 0, reconstructed_ = 0;
  double compute_ms_ = 0;
  Status status_ = Status::Ok();
};

}  // namespace

Expected<SessionDepthStats> ForEachDepthField(const std::string& path, const io::RigDescription& rig,
                                              const Triangulator::Options& triangulator_options,
                                              const std::function<bool(uint64_t)>& want, const DepthCallback& on_frame) {
  codec::CodecOptions options = rig.codec;
  options.projector_size = rig.calibration.projector_size;
  auto codec = codec::CreateCodec(options);
  if (!codec) return Status::Error(path + ": rig description: " + codec.message());
  auto triangulator = Triangulator::Create(rig.calibration, triangulator_options);
  if (!triangulator) return Status::Error(path + ": rig description: " + triangulator.message());
  Reader reader(std::move(*codec), std::move(*triangulator), want, on_frame);
  auto info = io::ReadSession(path, &reader, reader.cancel());
  if (!info) return info.status();
  reader.Finish();
  if (!reader.status()) return reader.status();
  SessionDepthStats stats;
  stats.groups = reader.stats();
  stats.reconstructed = reader.reconstructed();
  stats.compute_ms = reader.compute_ms();
  stats.info = std::move(*info);
  return stats;
}

Expected<DepthField> ReadDepthFrame(const std::string& path, const io::RigDescription& rig,
                                    const Triangulator::Options& triangulator, uint64_t index) {
  std::optional<DepthField> found;
  uint64_t last = 0;
  bool any = false;
  auto stats = ForEachDepthField(
      path, rig, triangulator,
      [&](uint64_t i) {
        last = i;
        any = true;
        return i == index;
      },
      [&](const DepthFrame& f, bool* stop) -> Status {
        found = DepthField{f.depth->points_mm.clone(), f.depth->texture.clone(), f.depth->valid.clone(),
                           f.depth->proj_column.clone(), f.depth->quality.clone()};
        *stop = true;
        return Status::Ok();
      });
  if (!stats) return stats.status();
  if (!found)
    return Status::Error(path + " has " + (any ? std::to_string(last + 1) : std::string("no")) + " 3D frames" +
                         (any ? " (0.." + std::to_string(last) + ")" : std::string()) + ", not frame " +
                         std::to_string(index));
  return std::move(*found);
}

}  // namespace articula::drivers
