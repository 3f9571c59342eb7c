#include "pipeline/reconstruct/session_speech.h"

#include "pipeline/reconstruct/session_depth.h"
#include "pipeline/codec/codec_factory.h"
#include "pipeline/sync/group_assembler.h"

namespace articula::reconstruct {

namespace {

constexpr double kMaxGapS = 600;

class SpeechReader final : public io::SessionVisitor {
 public:
  SpeechReader(SessionSpeech* out, const sync::GroupSyncOptions& grouping)
      : out_(out), assembler_(grouping), on_group_([this](sync::PatternGroup& g) {
          out_->frames.push_back({g.id.index, g.id.sensor_time_ns, g.frames.back().sensor_time_ns});
        }) {}

  void OnTrigger(const TriggerEvent& trigger) override { assembler_.AddTrigger(trigger); }
  void OnFrame(const CameraFrame& frame) override {
    CameraFrame identity = frame;
    identity.image = cv::Mat1b();  // only the identity is needed
    assembler_.Push(identity, on_group_);
  }

  void OnAudio(const io::AudioBlock& block) override {
    if (!error_.empty()) return;
    io::Audio& a = out_->audio;
    const std::string which = "audio block at sample " + std::to_string(block.first_sample);
    if (block.sample_rate_hz <= 0 || block.channels <= 0 ||
        block.samples.size() % static_cast<size_t>(block.channels) != 0) {
      error_ = which + ": rate " + std::to_string(block.sample_rate_hz) + " Hz, " + std::to_string(block.channels) +
               " channels, " + std::to_string(block.samples.size()) +
               " samples (expected a positive rate and channel count, whole frames)";
      return;
    }
    if (a.sample_rate_hz == 0) {
      // The track starts with the first block: its first sample is the
      // track's sample 0, whatever the stream counted before it.
      a.sample_rate_hz = block.sample_rate_hz;
      a.channels = block.channels;
      first_sample_ = block.first_sample;
      out_->origin_ns = block.time_ns;
    }
    if (block.sample_rate_hz != a.sample_rate_hz || block.channels != a.channels) {
      error_ = which + " is " + std::to_string(block.sample_rate_hz) + " Hz, " + std::to_string(block.channels) +
               " channels; the first was " + std::to_string(a.sample_rate_hz) + " Hz, " + std::to_string(a.channels);
      return;
    }
    if (block.first_sample < first_sample_) return;  // before the first block: not placeable
    const uint64_t frame = block.first_sample - first_sample_;
    const uint64_t have = a.samples.size() / static_cast<size_t>(a.channels);
    // A gap is filled with silence, but not one longer than a session: that
    // is a corrupt sample counter, not lost audio.
    if (frame > have + static_cast<uint64_t>(kMaxGapS * a.sample_rate_hz)) {
      error_ = which + " follows the audio before it by " + std::to_string((frame - have) / a.sample_rate_hz) +
               " s (expected consecutive blocks; gaps up to " + std::to_string(static_cast<int>(kMaxGapS)) + " s)";
      return;
    }
    const size_t at = static_cast<size_t>(frame) * static_cast<size_t>(a.channels);
    if (at > a.samples.size()) {
      out_->audio_gap_samples += (at - a.samples.size()) / static_cast<size_t>(a.channels);
      a.samples.resize(at, 0);
    }
    if (at + block.samples.size() > a.samples.size()) a.samples.resize(at + block.samples.size(), 0);
    std::copy(block.samples.begin(), block.samples.end(), a.samples.begin() + static_cast<std::ptrdiff_t>(at));
  }

  void OnTranscript(const io::TranscriptEntry& entry) override { out_->transcript.push_back(entry); }

  void Finish() { assembler_.Finish(on_group_); }
  const std::string& error() const { return error_; }

 private:
  SessionSpeech* out_;
  sync::GroupAssembler assembler_;
  sync::GroupAssembler::GroupSink on_group_;
  uint64_t first_sample_ = 0;
  std::string error_;
};

}  // namespace

Expected<SessionSpeech> ReadSessionSpeech(const std::string& path) {
  auto rig = ReadRig(path);
  if (!rig) return rig.status();
  auto codec = codec::CreateCodec(rig->codec);
  if (!codec) return Status::Error(path + ": " + codec.message());
  SessionSpeech out;
  out.pattern_count = (*codec)->PatternCount();
  auto grouping = SessionGrouping(path, *rig, out.pattern_count);
  if (!grouping) return grouping.status();
  SpeechReader reader(&out, *grouping);
  auto info = io::ReadSession(path, &reader);
  if (!info) return info.status();
  reader.Finish();
  out.warning = info->file.warning;
  if (!reader.error().empty()) return Status::Error(path + ": " + reader.error());
  if (out.audio.samples.empty())
    return Status::Error(path + ": no audio (expected a '" + std::string(io::kAudioTopic) + "' channel)");
  return out;
}

}  // namespace articula::reconstruct
