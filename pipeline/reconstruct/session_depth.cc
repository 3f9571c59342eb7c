#include "pipeline/reconstruct/session_depth.h"

#include <chrono>
#include <optional>

#include "pipeline/codec/codec_factory.h"

namespace articula::reconstruct {

Expected<io::RigDescription> ReadRig(const std::string& path) {
  auto info = io::ReadSessionHeader(path);
  if (!info) return info.status();
  if (!info->has_rig)
    return Status::Error(path + ": no rig description (expected metadata '" + std::string(io::kRigMetadata) +
                         "' and attachment '" + io::kCalibrationAttachment + "')");
  return info->rig;
}

Expected<sync::GroupSyncOptions> SessionGrouping(const std::string& path, const io::RigDescription& rig,
                                                 int pattern_count) {
  sync::GroupSyncOptions o = rig.sync;
  o.patterns.pattern_count = pattern_count;
  std::string error;
  if (!o.IsValid(&error))
    return Status::Error(path + ": rig description's pattern sync (metadata " + io::kRigMetadata + " sync.*): " + error);
  return o;
}

namespace {

class Reader final : public io::SessionVisitor {
 public:
  Reader(std::unique_ptr<codec::Codec> codec, Triangulator triangulator, const sync::GroupSyncOptions& grouping,
         const std::function<bool(uint64_t)>& want, const DepthCallback& on_frame)
      : codec_(std::move(codec)), triangulator_(std::move(triangulator)), assembler_(grouping), want_(want),
        on_frame_(on_frame), on_group_([this](sync::PatternGroup& g) { OnGroup(g); }) {}

  void OnTrigger(const TriggerEvent& trigger) override {
    if (!done_) assembler_.AddTrigger(trigger);
  }
  void OnFrame(const CameraFrame& frame) override {
    if (!done_) assembler_.Push(frame, on_group_);
  }
  void Finish() {
    if (!done_) assembler_.Finish(on_group_);
  }

  const Status& status() const { return status_; }
  const std::atomic<bool>* cancel() const { return &cancel_; }
  uint64_t reconstructed() const { return reconstructed_; }
  double compute_ms() const { return compute_ms_; }
  const sync::GroupAssembler& assembler() const { return assembler_; }

 private:
  void OnGroup(sync::PatternGroup& group) {
    if (done_ || (want_ && !want_(group.id.index))) return;
    const auto t0 = std::chrono::steady_clock::now();
    images_.clear();
    for (const auto& f : group.frames) images_.push_back(f.image);
    if (Status s = codec_->Decode(images_, &decoded_); !s) return Stop(s);
    if (Status s = triangulator_.Triangulate(&decoded_, &depth_); !s) return Stop(s);
    compute_ms_ += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    ++reconstructed_;
    bool stop = false;
    if (Status s = on_frame_({group.id, &depth_}, &stop); !s) return Stop(s);
    if (stop) {
      done_ = true;
      cancel_ = true;
    }
  }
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
  sync::GroupAssembler::GroupSink on_group_;
  std::vector<cv::Mat> images_;
  codec::DecodedGroup decoded_;
  DepthField depth_;
  bool done_ = false;
  std::atomic<bool> cancel_{false};
  uint64_t reconstructed_ = 0;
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
  auto grouping = SessionGrouping(path, rig, (*codec)->PatternCount());
  if (!grouping) return grouping.status();
  Reader reader(std::move(*codec), std::move(*triangulator), *grouping, want, on_frame);
  auto info = io::ReadSession(path, &reader, reader.cancel());
  if (!info) return info.status();
  reader.Finish();
  if (!reader.status()) return reader.status();
  SessionDepthStats stats;
  stats.groups = reader.assembler().stats();
  stats.patterns = reader.assembler().pattern_counters();
  stats.reconstructed = reader.reconstructed();
  stats.compute_ms = reader.compute_ms();
  stats.info = std::move(*info);
  return stats;
}

Expected<DepthField> ReadDepthFrame(const std::string& path, const io::RigDescription& rig,
                                    const Triangulator::Options& triangulator, uint64_t index) {
  std::optional<DepthField> found;
  uint64_t first = 0, last = 0, count = 0;
  bool any = false;
  auto stats = ForEachDepthField(
      path, rig, triangulator,
      [&](uint64_t i) {
        if (!any) first = i;
        last = i;
        ++count;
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
    return Status::Error(path + " has " +
                         (any ? std::to_string(count) + " 3D frames (" + std::to_string(first) + ".." +
                                    std::to_string(last) + ")"
                              : std::string("no 3D frames")) +
                         ", not frame " + std::to_string(index));
  return std::move(*found);
}

}  // namespace articula::reconstruct
