#include "pipeline/io/session.h"

#include <cstring>

#include "articula/session.pb.h"
#include "foxglove/RawImage.pb.h"
#include "pipeline/io/calibration_io.h"
#include "pipeline/io/proto_schema.h"

namespace articula::io {

namespace {

std::map<std::string, std::string> RigMetadata(const RigDescription& rig) {
  const sync::PatternAssignerOptions& p = rig.sync.patterns;
  std::map<std::string, std::string> m = {{"rig_id", rig.rig_id},
                                          {"codec", rig.codec.name},
                                          {"codec.periods", std::to_string(rig.codec.periods)},
                                          {"codec.bits", std::to_string(rig.codec.bits)},
                                          {"codec.threshold", std::to_string(rig.codec.threshold)},
                                          {"sync.pattern_source", sync::PatternSourceName(p.mode)},
                                          {"sync.frame_period_ns", std::to_string(p.frame_period_ns)},
                                          {"sync.tolerance_ns", std::to_string(p.tolerance_ns)},
                                          {"sync.trigger_offset_ns", std::to_string(p.trigger_offset_ns)},
                                          {"sync.sequence_phase", std::to_string(p.sequence_phase)},
                                          {"sync.wait_frames", std::to_string(rig.sync.max_wait_frames)}};
  if (rig.sync.sequence_origin) m["sync.sequence_origin"] = std::to_string(*rig.sync.sequence_origin);
  return m;
}

}  // namespace

mcap::WriterOptions SessionWriterOptions() {
  mcap::WriterOptions o;
  o.compression = "lz4";
  return o;
}

Expected<std::unique_ptr<SessionWriter>> SessionWriter::Create(const std::string& path, const RigDescription& rig,
                                                               const mcap::WriterOptions& options) {
  auto calibration = EncodeCalibration(rig.calibration, true);
  if (!calibration) return Status::Error(path + ": " + calibration.message());
  auto w = mcap::Writer::Open(path, options);
  if (!w) return w.status();
  std::unique_ptr<SessionWriter> s(new SessionWriter());
  s->writer_ = std::move(*w);
  mcap::Writer* m = s->writer_.get();
  auto image = AddProtobufChannel<foxglove::RawImage>(m, kImageTopic);
  auto info = AddProtobufChannel<proto::FrameInfo>(m, kFrameInfoTopic);
  auto trigger = AddProtobufChannel<proto::TriggerEvent>(m, kTriggerTopic);
  auto audio = AddProtobufChannel<proto::AudioChunk>(m, kAudioTopic);
  auto transcript = AddProtobufChannel<proto::Transcript>(m, kTranscriptTopic);
  for (const Status& st : {image.status(), info.status(), trigger.status(), audio.status(), transcript.status()})
    if (!st) return st;
  s->image_ = *image;
  s->info_ = *info;
  s->trigger_ = *trigger;
  s->audio_ = *audio;
  s->transcript_ = *transcript;
  if (Status st = m->WriteMetadata({kRigMetadata, RigMetadata(rig)}); !st) return st;
  if (Status st = m->WriteAttachment({0, 0, kCalibrationAttachment, "application/x-yaml", *calibration}); !st) return st;
  return s;
}

namespace {
// MCAP times are unsigned nanoseconds.
Status CheckTime(int64_t t, const char* what) {
  if (t < 0) return Status::Error(std::string("session: ") + what + " has a negative timestamp (" + std::to_string(t) + " ns)");
  return Status::Ok();
}
}  // namespace

Status SessionWriter::WriteFrame(const CameraFrame& frame) {
  if (Status s = CheckTime(frame.sensor_time_ns, "camera frame"); !s) return s;
  if (frame.image.empty() || frame.image.type() != CV_8UC1) return Status::Error("session: frame is not an 8-bit grey image");
  const uint64_t t = static_cast<uint64_t>(frame.sensor_time_ns);
  const uint32_t seq = static_cast<uint32_t>(frame.sequence);
  foxglove::RawImage image;
  image.mutable_timestamp()->set_seconds(frame.sensor_time_ns / 1000000000);
  image.mutable_timestamp()->set_nanos(static_cast<int32_t>(frame.sensor_time_ns % 1000000000));
  image.set_frame_id("camera");
  image.set_width(static_cast<uint32_t>(frame.image.cols));
  image.set_height(static_cast<uint32_t>(frame.image.rows));
  image.set_encoding("mono8");
  image.set_step(static_cast<uint32_t>(frame.image.cols));
  std::string* data = image.mutable_data();
  data->resize(static_cast<size_t>(frame.image.cols) * frame.image.rows);
  for (int y = 0; y < frame.image.rows; ++y)
    std::memcpy(data->data() + static_cast<size_t>(y) * frame.image.cols, frame.image.ptr(y), frame.image.cols);
  if (Status s = writer_->WriteMessage(image_, seq, t, t, image.SerializeAsString()); !s) return s;
  proto::FrameInfo info;
  info.set_sequence(frame.sequence);
  info.set_sensor_time_ns(frame.sensor_time_ns);
  info.set_host_time_ns(frame.host_time_ns);
  info.set_pattern_index(frame.pattern_index);
  return writer_->WriteMessage(info_, seq, t, t, info.SerializeAsString());
}

Status SessionWriter::WriteTrigger(const TriggerEvent& trigger) {
  if (Status s = CheckTime(trigger.time_ns, "trigger"); !s) return s;
  proto::TriggerEvent m;
  m.set_sequence(trigger.sequence);
  m.set_time_ns(trigger.time_ns);
  m.set_pattern_index(trigger.pattern_index);
  const uint64_t t = static_cast<uint64_t>(trigger.time_ns);
  return writer_->WriteMessage(trigger_, static_cast<uint32_t>(trigger.sequence), t, t, m.SerializeAsString());
}

Status SessionWriter::WriteAudio(const AudioBlock& audio) {
  if (Status s = CheckTime(audio.time_ns, "audio block"); !s) return s;
  proto::AudioChunk m;
  m.set_sample_rate_hz(static_cast<uint32_t>(audio.sample_rate_hz));
  m.set_channels(static_cast<uint32_t>(audio.channels));
  m.set_first_sample(audio.first_sample);
  m.set_pcm_s16le(std::string(reinterpret_cast<const char*>(audio.samples.data()), audio.samples.size() * 2));
  const uint64_t t = static_cast<uint64_t>(audio.time_ns);
  return writer_->WriteMessage(audio_, audio_seq_++, t, t, m.SerializeAsString());
}

Status SessionWriter::WriteTranscript(const TranscriptEntry& entry) {
  if (Status s = CheckTime(entry.start_ns, "transcript entry"); !s) return s;
  proto::Transcript m;
  m.set_text(entry.text);
  m.set_start_ns(entry.start_ns);
  m.set_end_ns(entry.end_ns);
  const uint64_t t = static_cast<uint64_t>(entry.start_ns);
  return writer_->WriteMessage(transcript_, transcript_seq_++, t, t, m.SerializeAsString());
}

Status SessionWriter::Close() { return writer_->Close(); }

namespace {

// Turns MCAP records into session events, checking schemas and decoding.
class Decoder final : public mcap::Visitor {
 public:
  Decoder(const std::string& path, SessionVisitor* out, SessionInfo* info) : path_(path), out_(out), info_(info) {}

  void OnSchema(const mcap::Schema& s) override { schemas_[s.id] = s.name; }
  void OnChannel(const mcap::Channel& c) override {
    const std::string schema = schemas_.count(c.schema_id) ? schemas_[c.schema_id] : "";
    static const std::map<std::string, std::string> kExpected = {
        {kImageTopic, "foxglove.RawImage"},          {kFrameInfoTopic, "articula.proto.FrameInfo"},
        {kTriggerTopic, "articula.proto.TriggerEvent"}, {kAudioTopic, "articula.proto.AudioChunk"},
        {kTranscriptTopic, "articula.proto.Transcript"}};
    auto it = kExpected.find(c.topic);
    if (it != kExpected.end() && (schema != it->second || c.message_encoding != "protobuf"))
      Fail("channel " + c.topic + " has schema '" + schema + "' (" + c.message_encoding + "), expected '" +
           it->second + "' (protobuf)");
    topic_[c.id] = c.topic;
    summary_index_[c.id] = info_->channels.size();
    info_->channels.push_back({c.topic, schema, 0, 0, 0});
  }
  void OnMessage(const mcap::Message& m) override {
    if (!error_.empty()) return;
    auto it = topic_.find(m.channel_id);
    if (it == topic_.end()) return Fail("message on channel " + std::to_string(m.channel_id) + " before its channel record");
    ChannelSummary& cs = info_->channels[summary_index_[m.channel_id]];
    if (cs.messages++ == 0) cs.first_time_ns = m.log_time;
    cs.last_time_ns = m.log_time;
    const std::string& topic = it->second;
    const int size = static_cast<int>(m.data.size());
    if (topic == kImageTopic) {
      if (!image_.ParseFromArray(m.data.data(), size)) return Fail(BadMessage(topic, cs.messages));
      if (image_.encoding() != "mono8" || image_.step() != image_.width() ||
          image_.data().size() != static_cast<size_t>(image_.width()) * image_.height())
        return Fail("camera image " + std::to_string(cs.messages) + " is not a packed mono8 image");
      image_seq_ = m.sequence;
      have_image_ = true;
    } else if (topic == kFrameInfoTopic) {
      proto::FrameInfo fi;
      if (!fi.ParseFromArray(m.data.data(), size)) return Fail(BadMessage(topic, cs.messages));
      if (!have_image_ || image_seq_ != m.sequence) return;  // its image was lost
      CameraFrame frame;
      frame.image = cv::Mat1b(static_cast<int>(image_.height()), static_cast<int>(image_.width()),
                              reinterpret_cast<uint8_t*>(image_.mutable_data()->data()));
      frame.sequence = fi.sequence();
      frame.sensor_time_ns = fi.sensor_time_ns();
      frame.host_time_ns = fi.host_time_ns();
      frame.pattern_index = fi.pattern_index();
      have_image_ = false;
      ++info_->frames;
      out_->OnFrame(frame);
    } else if (topic == kTriggerTopic) {
      proto::TriggerEvent t;
      if (!t.ParseFromArray(m.data.data(), size)) return Fail(BadMessage(topic, cs.messages));
      out_->OnTrigger({t.sequence(), t.time_ns(), t.pattern_index()});
    } else if (topic == kAudioTopic) {
      proto::AudioChunk a;
      if (!a.ParseFromArray(m.data.data(), size) || a.pcm_s16le().size() % 2 != 0)
        return Fail(BadMessage(topic, cs.messages));
      AudioBlock block;
      block.sample_rate_hz = static_cast<int>(a.sample_rate_hz());
      block.channels = static_cast<int>(a.channels());
      block.first_sample = a.first_sample();
      block.time_ns = static_cast<int64_t>(m.log_time);
      block.samples.resize(a.pcm_s16le().size() / 2);
      std::memcpy(block.samples.data(), a.pcm_s16le().data(), a.pcm_s16le().size());
      out_->OnAudio(block);
    } else if (topic == kTranscriptTopic) {
      proto::Transcript t;
      if (!t.ParseFromArray(m.data.data(), size)) return Fail(BadMessage(topic, cs.messages));
      out_->OnTranscript({t.text(), t.start_ns(), t.end_ns()});
    }
  }
  void OnMetadata(const mcap::Metadata& m) override {
    if (m.name != kRigMetadata) return;
    auto get = [&](const char* k) { auto it = m.entries.find(k); return it == m.entries.end() ? std::string() : it->second; };
    info_->rig.rig_id = get("rig_id");
    info_->rig.codec.name = get("codec");
    try {
      info_->rig.codec.periods = std::stoi(get("codec.periods"));
      info_->rig.codec.bits = std::stoi(get("codec.bits"));
      info_->rig.codec.threshold = std::stod(get("codec.threshold"));
    } catch (const std::exception&) {
      Fail("metadata " + std::string(kRigMetadata) + " has non-numeric codec options");
    }
    ReadSync(m.entries);
    rig_metadata_ = true;
  }
  // The sync.* keys; each one absent keeps its default (older sessions).
  void ReadSync(const std::map<std::string, std::string>& entries) {
    sync::GroupSyncOptions& s = info_->rig.sync;
    for (const auto& [key, value] : entries) {
      if (key.rfind("sync.", 0) != 0) continue;
      const std::string what = "metadata " + std::string(kRigMetadata) + " " + key + " '" + value + "'";
      if (key == "sync.pattern_source") {
        auto mode = sync::ParsePatternSource(value);
        if (!mode) return Fail(what + ": " + mode.message());
        s.patterns.mode = *mode;
        continue;
      }
      size_t used = 0;
      long long n = 0;
      try {
        n = std::stoll(value, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != value.size()) return Fail(what + ": expected an integer");
      if (key == "sync.frame_period_ns") s.patterns.frame_period_ns = n;
      else if (key == "sync.tolerance_ns") s.patterns.tolerance_ns = n;
      else if (key == "sync.trigger_offset_ns") s.patterns.trigger_offset_ns = n;
      else if (key == "sync.sequence_phase") s.patterns.sequence_phase = static_cast<int>(n);
      else if (key == "sync.wait_frames") s.max_wait_frames = static_cast<int>(n);
      else if (key == "sync.sequence_origin") {
        if (n < 0) return Fail(what + ": expected a camera sequence >= 0");
        s.sequence_origin = static_cast<uint64_t>(n);
      }
    }
  }
  void OnAttachment(const mcap::Attachment& a) override {
    if (a.name != kCalibrationAttachment) return;
    auto c = ParseCalibration(a.data, path_ + " attachment " + a.name);
    if (!c) return Fail(c.message());
    info_->rig.calibration = *c;
    calibration_ = true;
  }

  void Finish() {
    info_->has_rig = rig_metadata_ && calibration_;
    info_->rig.codec.projector_size = info_->rig.calibration.projector_size;
  }
  const std::string& error() const { return error_; }

 private:
  void Fail(const std::string& what) {
    if (error_.empty()) error_ = path_ + ": " + what;
  }
  static std::string BadMessage(const std::string& topic, uint64_t n) {
    return "message " + std::to_string(n) + " on " + topic + " does not decode as its schema";
  }

  std::string path_;
  SessionVisitor* out_;
  SessionInfo* info_;
  std::map<uint16_t, std::string> schemas_, topic_;
  std::map<uint16_t, size_t> summary_index_;
  foxglove::RawImage image_;
  uint32_t image_seq_ = 0;
  bool have_image_ = false, rig_metadata_ = false, calibration_ = false;
  std::string error_;
};

}  // namespace

namespace {

Expected<SessionInfo> Read(const std::string& path, SessionVisitor* visitor, const mcap::ReadOptions& options) {
  SessionVisitor none;
  SessionInfo info;
  Decoder decoder(path, visitor ? visitor : &none, &info);
  auto result = mcap::ReadFile(path, &decoder, options);
  if (!result) return result.status();
  if (!decoder.error().empty()) return Status::Error(decoder.error());
  decoder.Finish();
  info.file = *result;
  return info;
}

}  // namespace

Expected<SessionInfo> ReadSession(const std::string& path, SessionVisitor* visitor, const std::atomic<bool>* cancel,
                                  std::istream* opened) {
  mcap::ReadOptions options;
  options.cancel = cancel;
  options.opened = opened;
  return Read(path, visitor, options);
}

Expected<SessionInfo> ReadSessionHeader(const std::string& path) {
  mcap::ReadOptions options;
  options.skip_chunks = true;
  return Read(path, nullptr, options);
}

}  // namespace articula::io
