#include "drivers/replay/session_source.h"

#include <algorithm>

namespace articula::drivers {

namespace {

// The first frames of a session: whether it has triggers and its frame period.
class Probe final : public io::SessionVisitor {
 public:
  explicit Probe(std::atomic<bool>* cancel) : cancel_(cancel) {}
  void OnFrame(const CameraFrame& f) override {
    if (times_.empty()) first_sequence_ = f.sequence;
    times_.push_back(f.sensor_time_ns);
    if (times_.size() >= 16) *cancel_ = true;
  }
  void OnTrigger(const TriggerEvent&) override { triggers_ = true; }
  bool triggers() const { return triggers_; }
  size_t frames() const { return times_.size(); }
  uint64_t first_sequence() const { return first_sequence_; }
  // The median difference of the first sensor times (0 with fewer than two).
  int64_t period_ns() const {
    std::vector<int64_t> d;
    for (size_t i = 1; i < times_.size(); ++i) d.push_back(times_[i] - times_[i - 1]);
    if (d.empty()) return 0;
    std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
    return d[d.size() / 2];
  }

 private:
  std::atomic<bool>* cancel_;
  std::vector<int64_t> times_;
  uint64_t first_sequence_ = 0;
  bool triggers_ = false;
};

constexpr size_t kPendingTriggers = 64;

}  // namespace

bool SessionSourceOptions::IsValid(std::string* error) const {
  if (!(rate >= 0) || rate > 1000) {
    *error = "replay rate must be 0 (as fast as possible) or a speed-up in (0, 1000], got " + std::to_string(rate);
    return false;
  }
  if (buffered_audio < 1) {
    *error = "replay buffered_audio must be at least 1, got " + std::to_string(buffered_audio);
    return false;
  }
  if (buffered_frames < 2 || buffered_frames > 1024) {
    *error = "replay buffered_frames must be in 2..1024, got " + std::to_string(buffered_frames);
    return false;
  }
  return true;
}

// The reader thread's visitor: frames into buffers, triggers as they come,
// both shifted by the pass's offsets when looping.
class SessionSource::Reader final : public io::SessionVisitor {
 public:
  explicit Reader(SessionSource* s) : s_(s) {}
  void OnFrame(const CameraFrame& f) override {
    if (!have_first_) {
      first_sequence_ = f.sequence;
      first_time_ = f.sensor_time_ns;
      have_first_ = true;
    }
    last_sequence_ = f.sequence;
    last_time_ = f.sensor_time_ns;
    if (interrupted_) return;
    const int b = s_->AcquireBuffer();
    if (b < 0) {
      interrupted_ = true;
      return;
    }
    CameraFrame& dst = s_->buffers_[static_cast<size_t>(b)];
    f.image.copyTo(dst.image);
    dst.sequence = f.sequence + sequence_offset_;
    dst.sensor_time_ns = f.sensor_time_ns + time_offset_;
    dst.host_time_ns = f.host_time_ns;
    dst.pattern_index = f.pattern_index;
    Event e;
    e.kind = Event::Kind::kFrame;
    e.buffer = b;
    if (!s_->Push(e)) interrupted_ = true;
  }
  void OnTrigger(const TriggerEvent& t) override {
    if (!have_first_trigger_) {
      first_trigger_ = t.sequence;
      have_first_trigger_ = true;
    }
    last_trigger_ = t.sequence;
    if (interrupted_) return;
    Event e;
    e.kind = Event::Kind::kTrigger;
    e.trigger = t;
    e.trigger.sequence += trigger_offset_;
    e.trigger.time_ns += time_offset_;
    if (!s_->Push(e)) interrupted_ = true;
  }
  void OnAudio(const io::AudioBlock& a) override {
    if (interrupted_) return;
    io::AudioBlock b = a;
    b.time_ns += time_offset_;
    b.first_sample += sample_offset_;
    pass_rate_ = a.sample_rate_hz;
    std::lock_guard<std::mutex> lock(s_->side_mu_);
    if (s_->audio_.size() >= static_cast<size_t>(s_->options_.buffered_audio)) {
      s_->audio_.pop_front();
      s_->audio_dropped_.fetch_add(1);
    }
    s_->audio_.push_back(std::move(b));
  }
  void OnTranscript(const io::TranscriptEntry& t) override {
    if (interrupted_) return;
    io::TranscriptEntry e = t;
    e.start_ns += time_offset_;
    e.end_ns += time_offset_;
    std::lock_guard<std::mutex> lock(s_->side_mu_);
    if (s_->transcript_.size() < 1024) s_->transcript_.push_back(std::move(e));
  }
  // After a pass: the next continues where this one ended, one frame
  // period later.
  void NextPass(int64_t period_ns) {
    sequence_offset_ += last_sequence_ - first_sequence_ + 1;
    time_offset_ += last_time_ - first_time_ + period_ns;
    // Audio continues at the same place on the clock: the samples of the
    // pass's length, so first_sample stays time * rate.
    if (pass_rate_ > 0)
      sample_offset_ += static_cast<uint64_t>(static_cast<double>(last_time_ - first_time_ + period_ns) * 1e-9 *
                                              pass_rate_ + 0.5);

    if (have_first_trigger_) trigger_offset_ += last_trigger_ - first_trigger_ + 1;
    have_first_ = have_first_trigger_ = false;
  }
  bool interrupted() const { return interrupted_; }

 private:
  SessionSource* s_;
  bool interrupted_ = false;
  bool have_first_ = false, have_first_trigger_ = false;
  uint64_t first_sequence_ = 0, last_sequence_ = 0, first_trigger_ = 0, last_trigger_ = 0;
  int64_t first_time_ = 0, last_time_ = 0;
  uint64_t sequence_offset_ = 0, trigger_offset_ = 0, sample_offset_ = 0;
  int64_t time_offset_ = 0;
  int pass_rate_ = 0;
};

Expected<std::unique_ptr<SessionSource>> SessionSource::Open(const std::string& path,
                                                             const SessionSourceOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) return Status::Error(error);
  auto header = io::ReadSessionHeader(path);
  if (!header) return header.status();
  if (!header->has_rig)
    return Status::Error(path + ": no rig description (MCAP metadata '" + std::string(io::kRigMetadata) +
                         "' and attachment '" + io::kCalibrationAttachment + "'); cannot replay it");
  std::atomic<bool> stop{false};
  Probe probe(&stop);
  auto first = io::ReadSession(path, &probe, &stop);
  if (!first) return first.status();
  if (probe.frames() == 0) return Status::Error(path + ": the session has no camera frames to replay");

  std::unique_ptr<SessionSource> s(new SessionSource());
  s->path_ = path;
  s->file_.open(path, std::ios::binary);  // kept open: every pass reads it, descriptors or not
  if (!s->file_) return Status::Error(path + ": session file is not readable");
  s->options_ = options;
  s->rig_ = header->rig;
  s->has_triggers_ = probe.triggers();
  if (probe.period_ns() > 0) s->frame_period_ns_ = probe.period_ns();
  // Replaying numbers 3D frames as the recording did: from the origin of
  // the stream it was taken from, or (older sessions) its first frame.
  s->sequence_origin_ = header->rig.sync.sequence_origin.value_or(probe.first_sequence());
  s->rig_.sync.sequence_origin = s->sequence_origin_;
  s->rig_.sync.patterns.frame_period_ns = s->frame_period_ns_;
  const int n = options.buffered_frames;
  s->buffers_.resize(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    s->buffers_[static_cast<size_t>(i)].image.create(s->rig_.calibration.camera_size);
    s->free_buffers_.push_back(i);
  }
  // Triggers come about one per frame; room for bursts of them.
  s->events_.resize(static_cast<size_t>(8 * n));
  s->pending_triggers_.reserve(kPendingTriggers);
  s->reader_ = std::thread([p = s.get()] { p->ReadLoop(); });
  return s;
}

SessionSource::~SessionSource() {
  Interrupt();
  if (reader_.joinable()) reader_.join();
}

void SessionSource::Interrupt() {
  cancel_ = true;
  std::lock_guard<std::mutex> lock(mu_);
  cv_.notify_all();
}

int SessionSource::AcquireBuffer() {
  std::unique_lock<std::mutex> lock(mu_);
  cv_.wait(lock, [&] { return !free_buffers_.empty() || cancel_.load(); });
  if (cancel_.load()) return -1;
  const int b = free_buffers_.back();
  free_buffers_.pop_back();
  return b;
}

bool SessionSource::Push(const Event& event) {
  std::unique_lock<std::mutex> lock(mu_);
  cv_.wait(lock, [&] { return count_ < events_.size() || cancel_.load(); });
  if (cancel_.load() && event.kind != Event::Kind::kEnd) return false;
  if (count_ == events_.size()) return false;
  events_[(head_ + count_) % events_.size()] = event;
  ++count_;
  cv_.notify_all();
  return true;
}

void SessionSource::ReadLoop() {
  Reader reader(this);
  Status end = Status::Ok();
  for (;;) {
    auto info = io::ReadSession(path_, &reader, &cancel_, &file_);
    if (!info) {
      end = info.status();
      break;
    }
    if (reader.interrupted() || info->file.cancelled) {
      end = Status::Error("replay of " + path_ + " interrupted");
      break;
    }
    passes_.fetch_add(1);
    if (!options_.loop) {
      ended_ = true;
      end = Status::Error("replay: end of " + path_ +
                          (info->file.warning.empty() ? std::string() : " (" + info->file.warning + ")"));
      break;
    }
    reader.NextPass(frame_period_ns_);
  }
  std::lock_guard<std::mutex> lock(mu_);
  end_ = end;
  // The end goes last; it always has room once the consumer drains, and a
  // consumer that stopped waiting (interrupted) needs none.
  if (count_ < events_.size()) {
    events_[(head_ + count_) % events_.size()] = Event{Event::Kind::kEnd, -1, {}};
    ++count_;
  } else {
    ended_without_room_ = true;
  }
  cv_.notify_all();
}

Status SessionSource::Next(CameraFrame* frame) {
  for (;;) {
    Event e;
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [&] { return count_ > 0 || cancel_.load() || ended_without_room_; });
      if (cancel_.load()) return Status::Error("replay of " + path_ + " interrupted");
      if (count_ == 0) {
        if (ended_without_room_) return end_;
        return Status::Error("replay of " + path_ + " interrupted");
      }
      e = events_[head_];
      if (e.kind == Event::Kind::kEnd) return end_;  // stays: every later call ends too
      head_ = (head_ + 1) % events_.size();
      --count_;
      cv_.notify_all();
    }
    if (e.kind == Event::Kind::kTrigger) {
      if (pending_triggers_.size() < kPendingTriggers) {
        pending_triggers_.push_back(e.trigger);
      } else {
        triggers_dropped_.fetch_add(1);
      }
      continue;
    }
    CameraFrame& src = buffers_[static_cast<size_t>(e.buffer)];
    if (!started_) {
      started_ = true;
      first_time_ns_ = src.sensor_time_ns;
      start_ = std::chrono::steady_clock::now();
    }
    if (options_.rate > 0) {
      const auto due = start_ + std::chrono::nanoseconds(static_cast<int64_t>(
                                    static_cast<double>(src.sensor_time_ns - first_time_ns_) / options_.rate));
      std::unique_lock<std::mutex> lock(mu_);
      if (cv_.wait_until(lock, due, [&] { return cancel_.load(); }))
        return Status::Error("replay of " + path_ + " interrupted");
    }
    // Swap, so the consumer's buffer becomes the free one: no copy.
    std::swap(frame->image, src.image);
    if (frame->image.size() != src.image.size() || src.image.empty()) src.image.create(frame->image.size());
    frame->sequence = src.sequence;
    frame->sensor_time_ns = src.sensor_time_ns;
    frame->host_time_ns = src.host_time_ns;
    frame->pattern_index = src.pattern_index;
    ++delivered_;
    // The triggers that came before the frame in the file came with it: a
    // session holds frames and triggers in the order the host received them.
    std::lock_guard<std::mutex> lock(mu_);
    free_buffers_.push_back(e.buffer);
    cv_.notify_all();
    return Status::Ok();
  }
}

bool SessionSource::TakeAudio(io::AudioBlock* out) {
  std::lock_guard<std::mutex> lock(side_mu_);
  if (audio_.empty()) return false;
  *out = std::move(audio_.front());
  audio_.pop_front();
  return true;
}

bool SessionSource::TakeTranscript(io::TranscriptEntry* out) {
  std::lock_guard<std::mutex> lock(side_mu_);
  if (transcript_.empty()) return false;
  *out = std::move(transcript_.front());
  transcript_.pop_front();
  return true;
}

int SessionSource::TakeTriggers(TriggerEvent* out, int max) {
  const int n = std::min(max, static_cast<int>(pending_triggers_.size()));
  std::copy(pending_triggers_.begin(), pending_triggers_.begin() + n, out);
  pending_triggers_.erase(pending_triggers_.begin(), pending_triggers_.begin() + n);
  return n;
}

}  // namespace articula::drivers
