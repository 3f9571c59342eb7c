#include "daemon/decode_stage.h"

#include <stdexcept>

#include "daemon/newest_wins.h"

namespace articula::daemon {

DecodeStage::DecodeStage(const codec::Codec* codec, const Triangulator* triangulator, FramePool* frames,
                         SpscRing<SlotGroup>* in, SpscRing<SlotGroup>* done, DepthPool* depth_pool, SpscRing<int>* out,
                         bool lossless)
    : codec_(codec),
      triangulator_(triangulator),
      frames_(frames),
      in_(in),
      done_(done),
      depth_pool_(depth_pool),
      out_(out),
      lossless_(lossless) {
  // Every group decode holds is one sync sent: at most in's capacity waiting
  // plus the one in hand.
  if (done_->capacity() <= in_->capacity())
    throw std::invalid_argument("decode stage: the ring back to sync must hold more groups than the ring from it");
  images_.reserve(kMaxPatterns);
}

void DecodeStage::WarmUp(int pattern_count) {
  images_.clear();
  for (int i = 0; i < pattern_count && i < frames_->capacity(); ++i) {
    CameraFrame& f = frames_->frame(i);
    f.image.setTo(128);
    images_.push_back(f.image);
  }
  for (int slot = 0; slot < depth_pool_->capacity(); ++slot) {
    if (codec_->Decode(images_, &decoded_)) (void)triangulator_->Triangulate(&decoded_, &depth_pool_->item(slot).depth);
  }
  images_.clear();
}

void DecodeStage::HandBack(const SlotGroup& g) {
  done_->TryPush(g);  // never full (see the constructor)
}

bool DecodeStage::Step() {
  SlotGroup group;
  if (lossless_) {
    if (held_ < 0) held_ = depth_pool_->TryAcquire();
    if (held_ < 0) return false;  // wait for the next stage to free one
    if (!in_->TryPop(&group)) return false;
  } else if (!TakeNewest(in_, &group, [this](const SlotGroup& stale) {
               HandBack(stale);
               counters_.skipped_behind.fetch_add(1, std::memory_order_relaxed);
             })) {
    return false;
  }
  if (held_ < 0) held_ = depth_pool_->TryAcquire();
  if (held_ < 0) {
    HandBack(group);
    counters_.dropped_no_output.fetch_add(1, std::memory_order_relaxed);
    return true;
  }
  images_.clear();
  for (int i = 0; i < group.count; ++i) images_.push_back(frames_->frame(group.slots[static_cast<size_t>(i)]).image);
  DepthItem& item = depth_pool_->item(held_);
  Status s = codec_->Decode(images_, &decoded_);
  if (s) s = triangulator_->Triangulate(&decoded_, &item.depth);
  images_.clear();  // release the headers before the frames go back
  HandBack(group);
  if (!s) {
    {
      std::lock_guard<std::mutex> lock(error_mu_);
      if (last_error_ != s.message()) last_error_ = s.message();
    }
    counters_.failed.fetch_add(1, std::memory_order_relaxed);
    return true;  // the depth slot is kept for the next group
  }
  item.id = group.id;
  item.last_host_time_ns = group.last_host_time_ns;
  if (!out_->TryPush(held_)) {
    // Cannot happen while out holds as many slots as the depth pool has;
    // if it does, this field is overwritten by the next.
    counters_.dropped_no_output.fetch_add(1, std::memory_order_relaxed);
    return true;
  }
  held_ = -1;
  counters_.groups.fetch_add(1, std::memory_order_relaxed);
  return true;
}

}  // namespace articula::daemon
