// articulad's PUB socket (ZeroMQ): depth fields on topic "depth", each a
// multipart message [topic, DepthFieldHeader (proto/articula/stream.proto),
// depth payload, texture payload if enabled] in the wire form of
// pipeline/io/depth_encoding.h. Sends never block: a PUB socket drops a
// message for a subscriber whose queue (send_hwm messages) is full, so a
// slow or dead subscriber never slows the pipeline, and it sees the gap in
// publish_sequence.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "daemon/decode_stage.h"
#include "pipeline/core/calibration.h"
#include "pipeline/core/status.h"
#include "pipeline/io/depth_encoding.h"

namespace articula::daemon {

struct PublisherOptions {
  std::string endpoint = "tcp://127.0.0.1:5555";  // any ZeroMQ endpoint; port "*" picks a free one
  int send_hwm = 8;            // messages queued per subscriber before ZeroMQ drops for it
  bool texture = false;        // send the grey texture with each depth field
  std::string rig_id;
  double z_unit_mm = 0.02;
};

class Publisher {
 public:
  // Binds the socket; the error names the endpoint and ZeroMQ's reason.
  static Expected<std::unique_ptr<Publisher>> Create(const PublisherOptions& options, const Calibration& calibration);
  ~Publisher();
  Publisher(const Publisher&) = delete;
  Publisher& operator=(const Publisher&) = delete;

  // The endpoint bound (with a "*" port resolved).
  const std::string& endpoint() const { return endpoint_; }
  // Encodes and sends one depth field (3D frame `frame_index`).
  Status PublishDepth(const DepthItem& item, uint64_t frame_index);
  uint64_t published() const { return sequence_; }

 private:
  Publisher() = default;
  Status Send(const void* data, size_t size, bool more);

  PublisherOptions options_;
  io::DepthEncoding encoding_;
  io::DepthEncoder encoder_;
  std::vector<uint8_t> depth_payload_, texture_payload_;
  std::string header_bytes_;
  void* context_ = nullptr;
  void* socket_ = nullptr;
  std::string endpoint_;
  uint64_t sequence_ = 0;
};

}  // namespace articula::daemon
