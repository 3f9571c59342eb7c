#include "clients/cli/background_writer.h"

#include <utility>

namespace articula::cli {

BackgroundWriter::BackgroundWriter(size_t capacity) : capacity_(capacity > 0 ? capacity : 1) {
  thread_ = std::thread([this] { Run(); });
}

BackgroundWriter::~BackgroundWriter() {
  {
    std::unique_lock<std::mutex> lock(mu_);
    stop_ = true;
  }
  changed_.notify_all();
  thread_.join();
}

Status BackgroundWriter::Submit(std::function<Status()> write) {
  std::unique_lock<std::mutex> lock(mu_);
  changed_.wait(lock, [&] { return queue_.size() < capacity_ || !error_.ok(); });
  if (!error_.ok()) return error_;
  queue_.push_back(std::move(write));
  changed_.notify_all();
  return Status::Ok();
}

Status BackgroundWriter::Finish() {
  std::unique_lock<std::mutex> lock(mu_);
  changed_.wait(lock, [&] { return (queue_.empty() && !busy_) || !error_.ok(); });
  return error_;
}

void BackgroundWriter::Run() {
  std::unique_lock<std::mutex> lock(mu_);
  for (;;) {
    changed_.wait(lock, [&] { return !queue_.empty() || stop_; });
    if (queue_.empty()) return;  // stopping, all written
    std::function<Status()> write = std::move(queue_.front());
    queue_.pop_front();
    busy_ = true;
    lock.unlock();
    Status s = write();
    lock.lock();
    busy_ = false;
    if (!s.ok() && error_.ok()) error_ = std::move(s);
    // After a failure the rest are dropped, and waiters learn of it.
    if (!error_.ok()) queue_.clear();
    changed_.notify_all();
  }
}

}  // namespace articula::cli
