// A bounded lock-free ring between exactly one producer thread and one
// consumer thread: how the daemon's stages hand frames (slot indices) and
// groups to each other without locks, waits or allocation. TryPush fails when
// the ring is full, so the producer decides what to drop; it never blocks.
//
// Hand-written: of the chosen packages only oneTBB has concurrent queues,
// and those are multi-producer/multi-consumer with a blocking path. The
// layout is the classic one (head and tail on their own cache lines, each
// side caching the other's index to touch the shared line rarely).
#pragma once

#include <atomic>
#include <cstddef>
#include <new>
#include <vector>

namespace articula::daemon {

template <typename T>
class SpscRing {
 public:
  // Holds at least `capacity` items (rounded up to a power of two).
  explicit SpscRing(size_t capacity) {
    size_t n = 2;
    while (n < capacity) n *= 2;
    items_.resize(n);
    mask_ = n - 1;
  }
  SpscRing(const SpscRing&) = delete;
  SpscRing& operator=(const SpscRing&) = delete;

  size_t capacity() const { return mask_ + 1; }

  // Producer only. False (and nothing stored) when the ring is full.
  bool TryPush(const T& item) {
    const size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail - head_cache_ > mask_) {
      head_cache_ = head_.load(std::memory_order_acquire);
      if (tail - head_cache_ > mask_) return false;
    }
    items_[tail & mask_] = item;
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  // Consumer only. False when the ring is empty.
  bool TryPop(T* item) {
    const size_t head = head_.load(std::memory_order_relaxed);
    if (head == tail_cache_) {
      tail_cache_ = tail_.load(std::memory_order_acquire);
      if (head == tail_cache_) return false;
    }
    *item = items_[head & mask_];
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  // Items waiting, as seen from any thread (exact only when both sides rest):
  // for status reports (queue depths).
  size_t size() const {
    const size_t head = head_.load(std::memory_order_acquire);
    const size_t tail = tail_.load(std::memory_order_acquire);
    return tail - head;
  }

 private:
  static constexpr size_t kLine = 64;  // std::hardware_destructive_interference_size, which GCC 12 warns about
  std::vector<T> items_;
  size_t mask_ = 0;
  alignas(kLine) std::atomic<size_t> head_{0};  // next to pop; written by the consumer
  size_t tail_cache_ = 0;                        // the consumer's last view of tail_
  alignas(kLine) std::atomic<size_t> tail_{0};  // next to push; written by the producer
  size_t head_cache_ = 0;                        // the producer's last view of head_
};

}  // namespace articula::daemon
