// Recording a session while the daemon runs: the recorder thread takes
// what the capture thread copied into the RecordTap (every camera frame and
// trigger from the ingest boundary), and the audio and transcript of the
// source's AudioSource if it has one, and writes them with
// io::SessionWriter, the session format of the virtual rig, with the rig's
// description.
// Start opens the file first, so a path that cannot be written is refused
// at once, naming it. Stop (or the daemon's end) writes what was taken and
// closes the file cleanly; a crash or kill -9 leaves a file that reads back
// to its last flushed chunk (the writer flushes each chunk to the OS).
// A write failure (disk full) ends the recording with an error that Status
// reports; the daemon keeps running.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "daemon/record_tap.h"
#include "drivers/audio_source.h"
#include "pipeline/io/session.h"

namespace articula::daemon {

struct RecordingStatus {
  bool active = false;
  std::string path;
  uint64_t frames = 0, triggers = 0;  // written to the current (or last) recording
  uint64_t audio_blocks = 0, transcript_entries = 0;
  uint64_t dropped = 0;               // frames lost to it: the disk fell behind the tap's pool
  std::string error;                  // why the last recording ended, if it failed
};

class Recorder {
 public:
  // `audio` (optional) is drained all the time, into the recording while
  // one runs. The thread starts with Begin: a recording started before it
  // (from the config) holds the source's audio from its first block.
  Recorder(RecordTap* tap, io::RigDescription rig, drivers::AudioSource* audio = nullptr);
  void Begin();
  ~Recorder();  // stops a recording (closing its file) and the thread
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  // Control thread. Fails, naming the path (made absolute), when it exists
  // (recordings are never overwritten), cannot be created, or a recording
  // is running.
  Status Start(const std::string& path);
  // Writes everything taken so far and closes the file. Returns what was
  // recorded; an error when nothing was recording or the close failed.
  Expected<RecordingStatus> Stop();
  RecordingStatus status() const;

 private:
  void Run();
  void Fail(const std::string& error);  // recorder thread, writer_mu_ held
  void Count(uint64_t RecordingStatus::*counter);
  void WaitForTaken();
  std::string path() const;

  void WriteSideChannels();  // audio and transcript

  RecordTap* tap_;
  drivers::AudioSource* audio_;
  io::RigDescription rig_;
  // Never taken by the capture thread. writer_mu_: the file, held by the
  // recorder thread while it writes (and by Start/Stop to open or close it);
  // status_mu_: the counters, held briefly, so status readers (the main
  // thread, every 20 ms) never wait for the disk. Order: writer_mu_ first.
  std::mutex writer_mu_;
  mutable std::mutex status_mu_;
  std::unique_ptr<io::SessionWriter> writer_;
  RecordingStatus status_;
  uint64_t base_dropped_ = 0;
  std::atomic<uint64_t> handled_{0};  // items the recorder thread has taken from the tap
  std::atomic<uint64_t> passes_{0};   // of the recorder thread's loop
  std::atomic<bool> quit_{false};
  std::thread thread_;
};

}  // namespace articula::daemon
