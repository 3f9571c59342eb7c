// articulad's staged dataflow: capture -> pattern sync -> decode ->
// output, each stage a plain class (ingest.h, sync_stage.h, decode_stage.h)
// connected by bounded lock-free rings over preallocated pools, on three
// threads:
//   capture  Ingest::Run, never waiting for the pipeline (frames dropped and
//            counted when it is behind; lossless mode waits instead);
//   process  SyncStage and DecodeStage steps (sync is cheap; decode's
//            codec and triangulator use TBB's parallel loops);
//   output   the sink (mesh, publish) for each depth field, in order, with
//            its latency: the group's last frame's arrival to the sink's
//            return.
// Memory is fixed at construction whatever the load.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "daemon/decode_stage.h"
#include "daemon/frame_pool.h"
#include "daemon/ingest.h"
#include "daemon/latency_window.h"
#include "daemon/sync_stage.h"
#include "drivers/frame_source.h"
#include "pipeline/codec/codec_factory.h"
#include "pipeline/core/calibration.h"

namespace articula::daemon {

struct DataflowOptions {
  int frame_slots = 64;    // 320 ms of camera frames at 200 Hz
  int sync_ring = 64;      // frames waiting for sync
  int decode_ring = 2;     // complete groups waiting for decode (newest wins beyond)
  int depth_slots = 4;     // depth fields decoded and not yet out
  bool lossless = false;   // replay as fast as possible, every group processed
  int trigger_ring = 256;  // trigger events waiting for sync
  // Pattern sync and 3D frame numbering; pattern_count is set from the codec.
  sync::GroupSyncOptions sync;
  int record_slots = 128;  // frames copied for a recording, not yet on disk (640 ms at 200 Hz)
};

// The time of one 3D frame through the pipeline, host monotonic clock.
struct OutputTiming {
  int64_t last_frame_arrival_ns = 0;
  int64_t output_ns = 0;
  double latency_ms() const { return (output_ns - last_frame_arrival_ns) * 1e-6; }
};

// Called on the output thread for every depth field, in order; `item` is
// valid during the call only. timing.output_ns is the call's start; the
// latency recorded is to its return.
using DepthSink = std::function<void(const DepthItem& item, const OutputTiming& timing)>;

struct DataflowStatus {
  uint64_t frames = 0, frames_dropped_no_slot = 0, frames_dropped_queue_full = 0;
  uint64_t triggers = 0, triggers_dropped = 0;
  uint64_t groups = 0, groups_broken = 0, groups_dropped_behind = 0, sequence_gaps = 0;
  uint64_t frames_without_pattern = 0, trigger_glitches = 0, duplicate_triggers = 0, timestamp_jumps = 0;
  uint64_t decoded = 0, decode_skipped_behind = 0, decode_dropped_no_output = 0, decode_failed = 0;
  uint64_t out = 0;
  std::string decode_error;  // the last group decode refused, why
  size_t sync_queue = 0, decode_queue = 0, output_queue = 0;
  double latency_p50_ms = 0, latency_p99_ms = 0, latency_max_ms = 0;  // over the last 4096 3D frames
};

class Dataflow {
 public:
  // The codec and triangulator come from the rig's description (the
  // session's, or the live rig's), as in `articula reconstruct`.
  // `warm_output` (optional) runs on the output thread before the source
  // starts (the sink's buffers and thread state).
  static Expected<std::unique_ptr<Dataflow>> Create(const Calibration& calibration, const codec::CodecOptions& codec,
                                                    drivers::FrameSource* source, DepthSink sink,
                                                    const DataflowOptions& options,
                                                    std::function<void()> warm_output = {});
  ~Dataflow();  // stops and joins

  // Starts the process and output threads, lets each warm up (decode on
  // the process thread: codec, triangulator, depth slots and its TBB
  // arena; the sink's warm-up on the output thread), then starts capture:
  // first-use costs are paid before the first frame, not by it.
  void Start();
  // From any thread: capture stops after its current frame; what is in
  // flight still goes out.
  void Stop() {
    ingest_->Stop();
    source_->Interrupt();
  }
  // Until the source ends (or Stop) and everything in flight is out; the
  // source's final status (its end, or its failure).
  Status Wait();
  DataflowStatus status() const;
  // Where a Recorder takes frames from (the ingest boundary).
  RecordTap* record_tap() { return record_tap_.get(); }

 private:
  Dataflow() = default;
  void Process();
  void Output();

  DataflowOptions options_;
  std::unique_ptr<codec::Codec> codec_;
  std::unique_ptr<Triangulator> triangulator_;
  DepthSink sink_;
  std::function<void()> warm_output_;
  std::unique_ptr<FramePool> frames_;
  drivers::FrameSource* source_ = nullptr;
  std::unique_ptr<RecordTap> record_tap_;
  std::unique_ptr<SpscRing<TriggerEvent>> triggers_;
  std::unique_ptr<SpscRing<int>> to_sync_;
  std::unique_ptr<SpscRing<SlotGroup>> to_decode_, back_to_sync_;
  std::unique_ptr<DepthPool> depths_;
  std::unique_ptr<SpscRing<int>> to_output_;
  std::unique_ptr<Ingest> ingest_;
  std::unique_ptr<SyncStage> sync_;
  std::unique_ptr<DecodeStage> decode_;
  std::thread capture_, process_, output_;
  Status capture_status_ = Status::Ok();
  std::atomic<bool> captured_{false}, processed_{false};
  std::atomic<uint64_t> out_{0};
  LatencyWindow latency_;  // output thread and status readers only, never capture
  bool started_ = false, joined_ = false;
};

}  // namespace articula::daemon
