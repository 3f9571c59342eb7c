// Recorded sessions: MCAP files with protobuf schemas, written by the daemon
// and the virtual rig, read by replay and the offline tools. Channels
// (docs/FORMATS.md, "Sessions"):
//   /camera/image       foxglove.RawImage (mono8), viewable in Foxglove
//   /camera/frame_info  articula.proto.FrameInfo, the identity of each image
//                       (same log_time and MCAP sequence as its image)
//   /projector/trigger  articula.proto.TriggerEvent
//   /audio              articula.proto.AudioChunk (16-bit PCM)
//   /transcript         articula.proto.Transcript
// The rig description travels as MCAP metadata "articula.rig" (rig id, codec
// and its options, pattern sync and the stream's sequence origin) and the
// attachment "calibration.yml" (OpenCV FileStorage).
#pragma once

#include <atomic>
#include <cstdint>
#include <istream>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "pipeline/codec/codec_factory.h"
#include "pipeline/core/calibration.h"
#include "pipeline/core/camera_frame.h"
#include "pipeline/core/status.h"
#include "pipeline/core/trigger_event.h"
#include "pipeline/io/mcap_reader.h"
#include "pipeline/io/mcap_writer.h"
#include "pipeline/sync/group_sync.h"

namespace articula::io {

inline constexpr const char* kImageTopic = "/camera/image";
inline constexpr const char* kFrameInfoTopic = "/camera/frame_info";
inline constexpr const char* kTriggerTopic = "/projector/trigger";
inline constexpr const char* kAudioTopic = "/audio";
inline constexpr const char* kTranscriptTopic = "/transcript";
inline constexpr const char* kRigMetadata = "articula.rig";
inline constexpr const char* kCalibrationAttachment = "calibration.yml";

struct RigDescription {
  std::string rig_id;
  Calibration calibration;
  codec::CodecOptions codec;  // projector_size equals the calibration's
  // How the rig's camera frames became pattern groups and how 3D frames are
  // numbered (sync::GroupSync): the daemon records what it ran, so offline
  // tools group a recording as it was grouped live. pattern_count is the
  // codec's (set by whoever builds the codec). Sessions written before it
  // existed: frame tags, numbered from their first frame.
  sync::GroupSyncOptions sync;
};

using TriggerEvent = ::articula::TriggerEvent;  // pipeline/core, so that sync need not depend on io

struct AudioBlock {
  int sample_rate_hz = 0;
  int channels = 1;
  uint64_t first_sample = 0;
  int64_t time_ns = 0;
  std::vector<int16_t> samples;
};

struct TranscriptEntry {
  std::string text;
  int64_t start_ns = 0, end_ns = 0;
};

// Sessions use lz4-framed chunks: camera noise leaves zstd little to gain
// (about 30%) while its decompression limits whole-session reconstruction
// (docs/PERFORMANCE.md); lz4 decompresses several times faster.
mcap::WriterOptions SessionWriterOptions();

class SessionWriter {
 public:
  static Expected<std::unique_ptr<SessionWriter>> Create(const std::string& path, const RigDescription& rig,
                                                         const mcap::WriterOptions& options = SessionWriterOptions());
  Status WriteFrame(const CameraFrame& frame);
  Status WriteTrigger(const TriggerEvent& trigger);
  Status WriteAudio(const AudioBlock& audio);
  Status WriteTranscript(const TranscriptEntry& entry);
  Status Close();

 private:
  SessionWriter() = default;
  std::unique_ptr<mcap::Writer> writer_;
  uint16_t image_ = 0, info_ = 0, trigger_ = 0, audio_ = 0, transcript_ = 0;
  uint32_t audio_seq_ = 0, transcript_seq_ = 0;
};

class SessionVisitor {
 public:
  virtual ~SessionVisitor() = default;
  // The frame's image is valid during the call only; copy it to keep it.
  virtual void OnFrame(const CameraFrame&) {}
  virtual void OnTrigger(const TriggerEvent&) {}
  virtual void OnAudio(const AudioBlock&) {}
  virtual void OnTranscript(const TranscriptEntry&) {}
};

struct ChannelSummary {
  std::string topic, schema;
  uint64_t messages = 0;
  uint64_t first_time_ns = 0, last_time_ns = 0;
};

struct SessionInfo {
  bool has_rig = false;
  RigDescription rig;
  std::vector<ChannelSummary> channels;
  uint64_t frames = 0;
  mcap::ReadResult file;  // completeness and the truncation warning
};

// Reads a session front to back. Fails (nothing usable) on a file that is not
// MCAP or cut before its header, on a known channel with the wrong schema, or
// on a message that does not decode; a truncated file reads up to the cut,
// with info.file.warning saying what was lost.
// `cancel` (optional) ends the read early when it becomes true.
// `opened`: the file already open (path then only names it), read from its start.
Expected<SessionInfo> ReadSession(const std::string& path, SessionVisitor* visitor,
                                  const std::atomic<bool>* cancel = nullptr, std::istream* opened = nullptr);
// Only the rig description and channel list, skipping every chunk (fast).
Expected<SessionInfo> ReadSessionHeader(const std::string& path);

}  // namespace articula::io
