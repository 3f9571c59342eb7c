// Preallocated items handed between the daemon's stages by slot index, so
// that data moves without copying or allocating: camera frames (FramePool)
// and depth fields. One thread takes free slots (TryAcquire; none free means
// the stages after it are behind, and it drops and counts) and one thread
// gives them back (Release). Both ends are lock-free: the free list is an
// SpscRing whose producer is the releasing thread and whose consumer is the
// acquiring thread.
#pragma once

#include <stdexcept>
#include <vector>

#include "daemon/spsc_ring.h"

namespace articula::daemon {

template <typename T>
class SlotPool {
 public:
  // `slots` items, each set up by init(item) (buffers allocated here, once).
  template <typename Init>
  SlotPool(int slots, Init init) : items_(Checked(slots)), free_(Checked(slots)) {
    for (int i = 0; i < slots; ++i) {
      init(items_[static_cast<size_t>(i)]);
      free_.TryPush(i);  // before any thread runs: the constructor is both ends
    }
  }

  int capacity() const { return static_cast<int>(items_.size()); }
  T& item(int slot) { return items_[static_cast<size_t>(slot)]; }
  const T& item(int slot) const { return items_[static_cast<size_t>(slot)]; }

  // Acquiring thread only: a free slot, or -1 when every slot is in use.
  int TryAcquire() {
    int slot = -1;
    return free_.TryPop(&slot) ? slot : -1;
  }
  // Releasing thread only: the slot is free again. Never fails: the ring
  // holds every slot, and only acquired slots are released.
  void Release(int slot) { free_.TryPush(slot); }
  // Slots free now (for status; approximate while the stages run).
  int free_slots() const { return static_cast<int>(free_.size()); }

 private:
  static size_t Checked(int slots) {
    if (slots <= 0) throw std::invalid_argument("slot pool: the slot count must be positive");
    return static_cast<size_t>(slots);
  }
  std::vector<T> items_;
  SpscRing<int> free_;
};

}  // namespace articula::daemon
