// The decode stage: a complete pattern group (frame slots, from sync) is
// decoded by the session's codec and triangulated into a depth field in a
// preallocated slot, which goes on to the next stage; the frames go back to
// sync to be freed. The pipeline's functions do the work (codec::Codec,
// Triangulator), as in `articula reconstruct`, so the daemon's depth fields
// are the offline ones.
//
// Newest wins: when decode is slower than the groups arrive, it takes the
// newest waiting group and hands the older ones back unprocessed, counted,
// so latency stays bounded and memory fixed.
#pragma once

#include <atomic>
#include <mutex>
#include <cstdint>
#include <vector>

#include "daemon/depth_item.h"
#include "daemon/frame_pool.h"
#include "daemon/slot_pool.h"
#include "daemon/spsc_ring.h"
#include "daemon/sync_stage.h"
#include "pipeline/codec/codec.h"
#include "pipeline/core/depth_field.h"
#include "pipeline/triangulate/triangulator.h"

namespace articula::daemon {

using DepthPool = SlotPool<DepthItem>;

struct DecodeCounters {
  std::atomic<uint64_t> groups{0};               // decoded and passed on
  std::atomic<uint64_t> skipped_behind{0};       // older groups handed back unprocessed
  std::atomic<uint64_t> dropped_no_output{0};    // no free depth slot: the next stage is behind
  std::atomic<uint64_t> failed{0};               // the codec or triangulator refused the group
};

class DecodeStage {
 public:
  // Consumer of `in` (groups from sync); producer of `done` (groups back to
  // sync; it must hold more groups than `in`, so handing back never fails)
  // and of `out` (depth slots to the next stage); the acquiring thread of
  // `depth_pool`.
  // Lossless: every group in order, none skipped, waiting for a free depth
  // slot instead of dropping.
  DecodeStage(const codec::Codec* codec, const Triangulator* triangulator, FramePool* frames, SpscRing<SlotGroup>* in,
              SpscRing<SlotGroup>* done, DepthPool* depth_pool, SpscRing<int>* out, bool lossless = false);

  // Decodes the newest waiting group (lossless: the oldest), if any; false
  // when there was none (or, lossless, no free depth slot yet).
  bool Step();
  // Before the threads start: decodes a blank group into every depth slot,
  // so that the codec's, the triangulator's and the slots' buffers are
  // allocated (and paged in) before the first real group, which would
  // otherwise take several times longer and fall behind.
  void WarmUp(int pattern_count);
  const DecodeCounters& counters() const { return counters_; }
  // The last codec or triangulator error (for the log and status), empty
  // if none. Any thread.
  std::string last_error() const {
    std::lock_guard<std::mutex> lock(error_mu_);
    return last_error_;
  }

 private:
  void HandBack(const SlotGroup& g);

  const codec::Codec* codec_;
  const Triangulator* triangulator_;
  FramePool* frames_;
  SpscRing<SlotGroup>* in_;
  SpscRing<SlotGroup>* done_;
  DepthPool* depth_pool_;
  SpscRing<int>* out_;
  bool lossless_;
  std::vector<cv::Mat> images_;      // headers of the group's frames (no copies)
  codec::DecodedGroup decoded_;      // reused: its buffers are allocated once
  int held_ = -1;                    // a depth slot not yet passed on (out was full)
  mutable std::mutex error_mu_;  // taken only when a group fails, and by status readers
  std::string last_error_;
  DecodeCounters counters_;
};

}  // namespace articula::daemon
