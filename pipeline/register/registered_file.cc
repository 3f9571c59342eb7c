#include "pipeline/register/registered_file.h"

#include <atomic>
#include <map>

#include "pipeline/io/mcap_reader.h"

namespace articula::reg {

namespace {

Status CheckFrame(const proto::RegisteredFrame& f, uint32_t vertices, size_t markers) {
  const auto bad = [&](const std::string& what) {
    return Status::Error("3D frame " + std::to_string(f.frame_index()) + ": " + what);
  };
  if (f.schema_version() != 1) return bad("schema version " + std::to_string(f.schema_version()) + ", expected 1");
  if (f.vertex_count() != vertices)
    return bad(std::to_string(f.vertex_count()) + " vertices, the reference has " + std::to_string(vertices));
  if (f.shape().size() != 12ull * vertices) return bad("shape is not 3 float32 per vertex");
  if (!f.texture().empty() && f.texture().size() != vertices) return bad("texture is not 1 byte per vertex");
  if (f.vertex_valid().size() != vertices) return bad("vertex_valid is not 1 byte per vertex");
  if (f.rotation_size() != 9 || f.translation_size() != 3) return bad("the pose is not a 3x3 rotation and a translation");
  if (!f.marker_pixels().empty() && f.marker_pixels().size() != 8ull * markers)
    return bad("marker_pixels is not 2 float32 per reference marker");
  return Status::Ok();
}

class Reader : public io::mcap::Visitor {
 public:
  explicit Reader(const RegisteredFileCallbacks& callbacks) : cb_(callbacks) {}

  void OnChannel(const io::mcap::Channel& c) override { topics_[c.id] = c.topic; }
  void OnMetadata(const io::mcap::Metadata& m) override {
    if (m.name == "articula.registration") summary_.metadata = m.entries;
  }
  void OnMessage(const io::mcap::Message& m) override {
    if (!status_) return;
    const auto it = topics_.find(m.channel_id);
    if (it == topics_.end()) return;
    const std::string& topic = it->second;
    const int size = static_cast<int>(m.data.size());
    if (topic == "/registration/reference") {
      if (have_reference_) return Fail(topic + ": a second reference");
      if (!reference_.ParseFromArray(m.data.data(), size)) return Fail(topic + ": a message that does not parse");
      if (reference_.schema_version() != 1)
        return Fail(topic + ": schema version " + std::to_string(reference_.schema_version()) + ", expected 1");
      const uint32_t n = reference_.vertex_count();
      if (n == 0 || reference_.vertices().size() != 12ull * n || reference_.vertex_cells().size() != 4ull * n ||
          reference_.faces().size() % 12 != 0)
        return Fail(topic + ": vertices, cells or faces do not fit its vertex count " + std::to_string(n));
      have_reference_ = true;
      if (cb_.on_reference) Fail(cb_.on_reference(reference_));
    } else if (topic == "/registration/frame") {
      if (!have_reference_) return Fail(topic + ": a frame before the reference");
      if (have_crop_) return Fail(topic + ": a frame after the crop");
      if (!frame_.ParseFromArray(m.data.data(), size)) return Fail(topic + ": a message that does not parse");
      if (Status s = CheckFrame(frame_, reference_.vertex_count(), static_cast<size_t>(reference_.markers_size())); !s)
        return Fail(topic + ": " + s.message());
      ++summary_.frames;
      if (cb_.on_frame) Fail(cb_.on_frame(frame_));
    } else if (topic == "/registration/crop") {
      if (!have_reference_) return Fail(topic + ": the crop before the reference");
      proto::RegistrationCrop crop;
      if (!crop.ParseFromArray(m.data.data(), size)) return Fail(topic + ": a message that does not parse");
      if (crop.vertex_in_crop().size() != reference_.vertex_count())
        return Fail(topic + ": vertex_in_crop is not 1 byte per reference vertex");
      have_crop_ = true;
      if (cb_.on_crop) Fail(cb_.on_crop(crop));
    }
  }

  Status Finish() const {
    if (!status_) return status_;
    if (!have_reference_)
      return Status::Error("not a registered sequence (no /registration/reference message; written by `articula register`)");
    if (!have_crop_) return Status::Error("no /registration/crop message (the file was cut short)");
    return Status::Ok();
  }
  RegisteredFileSummary& summary() { return summary_; }

 private:
  void Fail(Status s) {
    if (status_ && !s) status_ = std::move(s);
  }
  void Fail(const std::string& message) { Fail(Status::Error(message)); }

  const RegisteredFileCallbacks& cb_;
  std::map<uint16_t, std::string> topics_;
  proto::RegistrationReference reference_;
  proto::RegisteredFrame frame_;
  bool have_reference_ = false, have_crop_ = false;
  Status status_ = Status::Ok();
  RegisteredFileSummary summary_;
};

}  // namespace

Expected<RegisteredFileSummary> ReadRegisteredFile(const std::string& path, const RegisteredFileCallbacks& callbacks) {
  Reader reader(callbacks);
  auto r = io::mcap::ReadFile(path, &reader);
  if (!r) return Status::Error(path + ": " + r.message());
  if (Status s = reader.Finish(); !s) return Status::Error(path + ": " + s.message());
  reader.summary().warning = r->warning;
  return std::move(reader.summary());
}

Expected<RegisteredFileHeader> ReadRegisteredHeader(const std::string& path) {
  RegisteredFileHeader header;
  std::atomic<bool> stop{false};
  RegisteredFileCallbacks cb;
  cb.on_reference = [&](const proto::RegistrationReference& r) {
    header.reference = r;
    stop = true;
    return Status::Ok();
  };
  Reader reader(cb);
  io::mcap::ReadOptions options;
  options.cancel = &stop;
  auto r = io::mcap::ReadFile(path, &reader, options);
  if (!r) return Status::Error(path + ": " + r.message());
  if (!stop) {
    const Status s = reader.Finish();
    return Status::Error(path + ": " + (s ? std::string("no reference") : s.message()));
  }
  header.metadata = reader.summary().metadata;
  return header;
}

std::vector<std::string> RegisteredSessions(const std::map<std::string, std::string>& metadata) {
  std::vector<std::string> out;
  for (size_t i = 0;; ++i) {
    const auto it = metadata.find("session." + std::to_string(i));
    if (it == metadata.end()) break;
    out.push_back(it->second);
  }
  return out;
}

}  // namespace articula::reg
