#include "daemon/recorder.h"

#include <chrono>
#include <filesystem>

namespace articula::daemon {

Recorder::Recorder(RecordTap* tap, io::RigDescription rig, drivers::AudioSource* audio)
    : tap_(tap), audio_(audio), rig_(std::move(rig)) {}

void Recorder::Begin() {
  if (!thread_.joinable()) thread_ = std::thread([this] { Run(); });
}

Recorder::~Recorder() {
  if (status().active) (void)Stop();
  quit_ = true;
  if (thread_.joinable()) thread_.join();
}

Status Recorder::Start(const std::string& path) {
  if (path.empty()) return Status::Error("record: a file path is needed");
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (status_.active) return Status::Error("record: already recording to " + status_.path);
  }
  std::error_code ec;
  if (std::filesystem::exists(path, ec))
    return Status::Error("record: " + path + " exists; a recording never overwrites a file (choose another name)");
  auto w = io::SessionWriter::Create(path, rig_);
  if (!w) return Status::Error("record: cannot write " + path + ": " + w.message());
  {
    std::lock_guard<std::mutex> lock(mu_);
    writer_ = std::move(*w);
    status_ = RecordingStatus();
    status_.active = true;
    status_.path = path;
    base_dropped_ = tap_->dropped();
  }
  tap_->SetActive(true);
  return Status::Ok();
}

Expected<RecordingStatus> Recorder::Stop() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (!status_.active)
      return Status::Error(status_.error.empty() ? "record: not recording"
                                                 : "record: not recording (the last recording ended: " +
                                                       status_.error + ")");
  }
  tap_->SetActive(false);
  // Everything the capture thread took is in the ring now; wait for the
  // recorder thread to write it.
  const uint64_t taken = tap_->pushed();
  while (thread_.joinable() && handled_.load() < taken) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  // And the audio that arrived by now: a whole pass of the recorder's loop
  // that began after this point drains it.
  const uint64_t pass = passes_.load();
  while (thread_.joinable() && passes_.load() < pass + 2) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  std::lock_guard<std::mutex> lock(mu_);
  status_.active = false;
  status_.dropped = tap_->dropped() - base_dropped_;
  if (writer_) {
    Status closed = writer_->Close();
    writer_.reset();
    if (!closed) {
      status_.error = "record: closing " + status_.path + ": " + closed.message();
      return Status::Error(status_.error);
    }
  }
  if (!status_.error.empty()) return Status::Error(status_.error);
  return status_;
}

RecordingStatus Recorder::status() const {
  std::lock_guard<std::mutex> lock(mu_);
  RecordingStatus s = status_;
  if (s.active) s.dropped = tap_->dropped() - base_dropped_;
  return s;
}

void Recorder::Fail(const std::string& error) {
  status_.error = error;
  status_.active = false;
  status_.dropped = tap_->dropped() - base_dropped_;
  tap_->SetActive(false);
  if (writer_) (void)writer_->Close();  // what was written stays readable
  writer_.reset();
}

void Recorder::WriteSideChannels() {
  if (!audio_) return;
  io::AudioBlock block;
  while (audio_->TakeAudio(&block)) {
    std::lock_guard<std::mutex> lock(mu_);
    if (!writer_) continue;
    if (Status s = writer_->WriteAudio(block); !s) {
      Fail("record: writing " + status_.path + ": " + s.message());
    } else {
      ++status_.audio_blocks;
    }
  }
  io::TranscriptEntry entry;
  while (audio_->TakeTranscript(&entry)) {
    std::lock_guard<std::mutex> lock(mu_);
    if (!writer_) continue;
    if (Status s = writer_->WriteTranscript(entry); !s) {
      Fail("record: writing " + status_.path + ": " + s.message());
    } else {
      ++status_.transcript_entries;
    }
  }
}

void Recorder::Run() {
  RecordItem item;
  while (!quit_.load()) {
    passes_.fetch_add(1);
    WriteSideChannels();
    if (!tap_->TryPop(&item)) {
      std::this_thread::sleep_for(std::chrono::microseconds(500));
      continue;
    }
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (writer_) {
        if (item.slot >= 0) {
          if (Status s = writer_->WriteFrame(tap_->frame(item.slot)); !s) {
            Fail("record: writing " + status_.path + ": " + s.message());
          } else {
            ++status_.frames;
          }
        } else if (Status s = writer_->WriteTrigger(item.trigger); !s) {
          Fail("record: writing " + status_.path + ": " + s.message());
        } else {
          ++status_.triggers;
        }
      }
    }
    if (item.slot >= 0) tap_->Release(item.slot);
    handled_.fetch_add(1);
  }
}

}  // namespace articula::daemon
