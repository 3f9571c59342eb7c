// A recorded session (pipeline/io/session.h) behind the FrameSource
// interface: its camera frames in recorded order, each with the projector
// triggers recorded before it (a session holds both in the order the host
// received them), played at the session's own rate (the
// sensor clock), faster or slower, or as fast as it reads (rate 0, for
// lossless replay), once or looped. Looping continues the sensor sequence,
// the trigger counter and the sensor clock across passes, as a camera
// would, so pattern sync sees one unbroken stream.
//
// A reader thread decodes the file ahead of the consumer into a few
// preallocated frame buffers; the consumer never waits for the disk unless
// the reader is behind. Memory is fixed by `buffered_frames`.
//
// The session's audio and transcript come out through AudioSource (for a
// recording of the replay), shifted like the frames when looping; at most
// `buffered_audio` blocks wait (a minute at 0.1 s blocks), older ones are
// dropped and counted when nobody takes them.
#pragma once

#include <atomic>
#include <fstream>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "drivers/audio_source.h"
#include "drivers/frame_source.h"
#include "pipeline/io/session.h"

namespace articula::drivers {

struct SessionSourceOptions {
  // 1: the recorded rate; 2: twice as fast; 0: no pacing (as fast as read).
  double rate = 1.0;
  bool loop = false;
  int buffered_frames = 8;
  int buffered_audio = 600;
  bool IsValid(std::string* error) const;
};

class SessionSource final : public FrameSource, public AudioSource {
 public:
  // Reads the session's rig description; errors name the file and what is
  // missing (not a session, no rig description, no camera frames).
  static Expected<std::unique_ptr<SessionSource>> Open(const std::string& path, const SessionSourceOptions& options);
  ~SessionSource() override;
  SessionSource(const SessionSource&) = delete;
  SessionSource& operator=(const SessionSource&) = delete;

  // The session's rig description; its sync's origin and frame period are
  // the ones this source replays with.
  const io::RigDescription& rig() const override { return rig_; }
  const std::string& path() const { return path_; }
  // The median sensor-time step of the session's first frames.
  int64_t frame_period_ns() const override { return frame_period_ns_; }
  // The recorded stream origin, or the session's first frame.
  uint64_t sequence_origin() const override { return sequence_origin_; }
  SourceCounters counters() const override { return {triggers_dropped(), audio_dropped()}; }
  AudioSource* audio() override { return this; }

  Status Next(CameraFrame* frame) override;
  bool has_triggers() const override { return has_triggers_; }
  int TakeTriggers(TriggerEvent* out, int max) override;
  void Interrupt() override;
  bool ended() const override { return ended_.load(); }
  bool TakeAudio(io::AudioBlock* out) override;
  bool TakeTranscript(io::TranscriptEntry* out) override;
  uint64_t audio_dropped() const { return audio_dropped_.load(); }
  // Triggers dropped because more than 64 came between two frames (a
  // corrupt session): the frames they belong to find no trigger.
  uint64_t triggers_dropped() const { return triggers_dropped_.load(); }

  uint64_t delivered() const { return delivered_; }
  // Completed passes over the file (looping).
  uint64_t passes() const { return passes_.load(); }

 private:
  struct Event {
    enum class Kind { kFrame, kTrigger, kEnd } kind = Kind::kFrame;
    int buffer = -1;          // kFrame: the buffer holding it
    TriggerEvent trigger;     // kTrigger
  };
  class Reader;
  SessionSource() = default;
  void ReadLoop();
  // Reader side: waits for room; false when interrupted.
  bool Push(const Event& event);
  int AcquireBuffer();  // -1 when interrupted

  std::string path_;
  std::ifstream file_;  // open for the source's life
  SessionSourceOptions options_;
  io::RigDescription rig_;
  bool has_triggers_ = false;
  int64_t frame_period_ns_ = 5'000'000;
  uint64_t sequence_origin_ = 0;

  std::mutex mu_;
  std::condition_variable cv_;
  std::vector<CameraFrame> buffers_;
  std::vector<int> free_buffers_;
  std::vector<Event> events_;  // a ring, events_.size() capacity
  size_t head_ = 0, count_ = 0;
  Status end_ = Status::Ok();  // what the kEnd event reports
  bool ended_without_room_ = false;
  std::atomic<bool> cancel_{false};
  std::atomic<uint64_t> passes_{0};
  std::atomic<bool> ended_{false};  // the last pass read to the file's end

  std::mutex side_mu_;  // audio and transcript: reader thread and their consumer
  std::deque<io::AudioBlock> audio_;
  std::deque<io::TranscriptEntry> transcript_;
  std::atomic<uint64_t> audio_dropped_{0}, triggers_dropped_{0};

  std::vector<TriggerEvent> pending_triggers_;  // consumer side, capacity fixed
  uint64_t delivered_ = 0;
  bool started_ = false;
  int64_t first_time_ns_ = 0;
  std::chrono::steady_clock::time_point start_;
  std::thread reader_;
};

}  // namespace articula::drivers
