// The last `capacity` latencies of a stage (ms), and their percentiles for
// the status. Add is one stage thread's; Summary any thread's. The vector
// is reserved once, so adding never allocates.
#pragma once

#include <algorithm>
#include <cstddef>
#include <mutex>
#include <vector>

namespace articula::daemon {

struct LatencySummary {
  double p50_ms = 0, p99_ms = 0, max_ms = 0;
};

class LatencyWindow {
 public:
  explicit LatencyWindow(size_t capacity = 4096) : capacity_(capacity) { values_.reserve(capacity); }

  void Add(double ms) {
    std::lock_guard<std::mutex> lock(mu_);
    if (values_.size() < capacity_) {
      values_.push_back(ms);
    } else {
      values_[next_] = ms;
      next_ = (next_ + 1) % capacity_;
    }
  }

  LatencySummary Summary() const {
    std::vector<double> v;
    {
      std::lock_guard<std::mutex> lock(mu_);
      v = values_;
    }
    LatencySummary s;
    if (v.empty()) return s;
    s.max_ms = *std::max_element(v.begin(), v.end());
    s.p50_ms = Percentile(&v, 0.5);
    s.p99_ms = Percentile(&v, 0.99);
    return s;
  }

 private:
  static double Percentile(std::vector<double>* v, double p) {
    const size_t k = std::min(v->size() - 1, static_cast<size_t>(p * static_cast<double>(v->size())));
    std::nth_element(v->begin(), v->begin() + static_cast<std::ptrdiff_t>(k), v->end());
    return (*v)[k];
  }

  size_t capacity_;
  mutable std::mutex mu_;
  std::vector<double> values_;  // a ring once full
  size_t next_ = 0;
};

}  // namespace articula::daemon
