#include "daemon/dataflow.h"

#include "daemon/clock.h"

#include <algorithm>
#include <chrono>
#include <latch>

namespace articula::daemon {

namespace {

// How long an idle stage sleeps before looking again: short against the
// 25 ms between 3D frames, long enough not to burn a core.
constexpr auto kIdle = std::chrono::microseconds(100);

}  // namespace

Expected<std::unique_ptr<Dataflow>> Dataflow::Create(const Calibration& calibration, const codec::CodecOptions& codec,
                                                     drivers::FrameSource* source, DepthSink sink,
                                                     const DataflowOptions& options,
                                                     std::function<void()> warm_output) {
  if (options.frame_slots < 1 || options.sync_ring < 1 || options.decode_ring < 1 || options.depth_slots < 1)
    return Status::Error("dataflow: frame_slots, sync_ring, decode_ring and depth_slots must be at least 1");
  if (options.trigger_ring < 1 || options.record_slots < 1)
    return Status::Error("dataflow: trigger_ring and record_slots must be at least 1");
  std::unique_ptr<Dataflow> d(new Dataflow());
  d->options_ = options;
  auto c = codec::CreateCodec(codec);
  if (!c) return c.status();
  d->codec_ = std::move(*c);
  if (d->codec_->PatternCount() > kMaxPatterns)
    return Status::Error("dataflow: the codec's " + std::to_string(d->codec_->PatternCount()) + " patterns exceed " +
                         std::to_string(kMaxPatterns));
  auto t = Triangulator::Create(calibration);
  if (!t) return t.status();
  d->triangulator_ = std::make_unique<Triangulator>(std::move(*t));
  d->sink_ = std::move(sink);
  d->warm_output_ = std::move(warm_output);
  d->frames_ = std::make_unique<FramePool>(options.frame_slots, calibration.camera_size);
  d->source_ = source;
  d->record_tap_ = std::make_unique<RecordTap>(options.record_slots, calibration.camera_size);
  d->triggers_ = std::make_unique<SpscRing<TriggerEvent>>(static_cast<size_t>(options.trigger_ring));
  d->to_sync_ = std::make_unique<SpscRing<int>>(options.sync_ring);
  d->to_decode_ = std::make_unique<SpscRing<SlotGroup>>(options.decode_ring);
  d->back_to_sync_ = std::make_unique<SpscRing<SlotGroup>>(2 * d->to_decode_->capacity());
  d->depths_ = std::make_unique<DepthPool>(options.depth_slots, [](DepthItem&) {});
  d->to_output_ = std::make_unique<SpscRing<int>>(options.depth_slots);
  d->ingest_ = std::make_unique<Ingest>(source, d->frames_.get(), d->to_sync_.get(),
                                        IngestOptions{.lossless = options.lossless, .stamp_arrival = true},
                                        d->triggers_.get(), d->record_tap_.get());
  sync::GroupSyncOptions grouping = options.sync;
  grouping.patterns.pattern_count = d->codec_->PatternCount();
  std::string error;
  if (!grouping.IsValid(&error)) return Status::Error("dataflow: pattern sync: " + error);
  d->sync_ = std::make_unique<SyncStage>(grouping, d->frames_.get(), d->to_sync_.get(), d->to_decode_.get(),
                                         d->back_to_sync_.get(), options.lossless, d->triggers_.get());
  d->decode_ = std::make_unique<DecodeStage>(d->codec_.get(), d->triangulator_.get(), d->frames_.get(),
                                             d->to_decode_.get(), d->back_to_sync_.get(), d->depths_.get(),
                                             d->to_output_.get(), options.lossless);
  return d;
}

Dataflow::~Dataflow() {
  if (started_ && !joined_) {
    Stop();
    (void)Wait();
  }
}

void Dataflow::Start() {
  if (started_) return;
  started_ = true;
  std::latch warm(2);
  process_ = std::thread([this, &warm] {
    decode_->WarmUp(codec_->PatternCount());
    warm.count_down();
    Process();
  });
  output_ = std::thread([this, &warm] {
    if (warm_output_) warm_output_();
    warm.count_down();
    Output();
  });
  warm.wait();
  capture_ = std::thread([this] {
    capture_status_ = ingest_->Run();
    captured_ = true;
  });
}

void Dataflow::Process() {
  for (;;) {
    const bool worked = sync_->Step() | decode_->Step();
    if (worked) continue;
    // Done once capture has ended and nothing it sent is left: frames for
    // sync, and groups for decode.
    if (captured_.load() && to_sync_->size() == 0) {
      if (sync_->Flush()) continue;  // a frame that waited for its trigger
      if (to_decode_->size() == 0 && !sync_->waiting()) break;
    }
    std::this_thread::sleep_for(kIdle);
  }
  sync_->Finish();
  processed_ = true;
}

void Dataflow::Output() {
  for (;;) {
    int slot = -1;
    if (!to_output_->TryPop(&slot)) {
      if (processed_.load() && to_output_->size() == 0) break;
      std::this_thread::sleep_for(kIdle);
      continue;
    }
    const DepthItem& item = depths_->item(slot);
    OutputTiming timing;
    timing.last_frame_arrival_ns = item.last_host_time_ns;
    timing.output_ns = NowNs();
    if (sink_) sink_(item, timing);
    // Latency counts the sink's work too (mesh, encoding, sends): until it
    // returns, the 3D frame is not out.
    timing.output_ns = NowNs();
    depths_->Release(slot);
    out_.fetch_add(1, std::memory_order_relaxed);
    latency_.Add(timing.latency_ms());
  }
}

Status Dataflow::Wait() {
  if (!started_ || joined_) return capture_status_;
  capture_.join();
  process_.join();
  output_.join();
  joined_ = true;
  return capture_status_;
}

DataflowStatus Dataflow::status() const {
  DataflowStatus s;
  const IngestCounters& i = ingest_->counters();
  s.frames = i.frames.load();
  s.frames_dropped_no_slot = i.dropped_no_slot.load();
  s.frames_dropped_queue_full = i.dropped_queue_full.load();
  s.triggers = i.triggers.load();
  s.triggers_dropped = i.triggers_dropped.load();
  const SyncCounters& y = sync_->counters();
  s.groups = y.groups.load();
  s.groups_broken = y.groups_broken.load();
  s.groups_dropped_behind = y.groups_dropped_behind.load();
  s.sequence_gaps = y.sequence_gaps.load();
  s.frames_without_pattern = y.frames_without_pattern.load();
  s.trigger_glitches = y.trigger_glitches.load();
  s.duplicate_triggers = y.duplicate_triggers.load();
  s.timestamp_jumps = y.timestamp_jumps.load();
  const DecodeCounters& d = decode_->counters();
  s.decoded = d.groups.load();
  s.decode_skipped_behind = d.skipped_behind.load();
  s.decode_dropped_no_output = d.dropped_no_output.load();
  s.decode_failed = d.failed.load();
  if (s.decode_failed > 0) s.decode_error = decode_->last_error();
  s.out = out_.load();
  s.sync_queue = to_sync_->size();
  s.decode_queue = to_decode_->size();
  s.output_queue = to_output_->size();
  const LatencySummary latency = latency_.Summary();
  s.latency_p50_ms = latency.p50_ms;
  s.latency_p99_ms = latency.p99_ms;
  s.latency_max_ms = latency.max_ms;
  return s;
}

}  // namespace articula::daemon
