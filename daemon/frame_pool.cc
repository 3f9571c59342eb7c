#include "daemon/frame_pool.h"

#include <stdexcept>

namespace articula::daemon {

namespace {
size_t CheckedSlots(int slots) {
  if (slots <= 0) throw std::invalid_argument("frame pool: the slot count must be positive");
  return static_cast<size_t>(slots);
}
}  // namespace

FramePool::FramePool(int slots, cv::Size size) : frames_(CheckedSlots(slots)), free_(CheckedSlots(slots)) {
  for (int i = 0; i < slots; ++i) {
    frames_[static_cast<size_t>(i)].image.create(size);
    free_.TryPush(i);  // before any thread runs: the constructor is both ends
  }
}

int FramePool::TryAcquire() {
  int slot = -1;
  return free_.TryPop(&slot) ? slot : -1;
}

void FramePool::Release(int slot) {
  // Never fails: the ring holds every slot, and a slot is only released
  // after it was acquired.
  free_.TryPush(slot);
}

}  // namespace articula::daemon
