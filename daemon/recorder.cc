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

void Recorder::WaitForTaken() {
  // What the capture thread put in the tap's ring is written (or, with no
  // recording open, discarded) by the recorder thread.
  const uint64_t taken = tap_->pushed();
  while (thread_.joinable() && handled_.load() < taken) std::this_thread::sleep_for(std::chrono::milliseconds(1));
}

Status Recorder::Start(const std::string& requested) {
  if (requested.empty()) return Status::Error("record: a file path is needed");
  std::error_code ec;
  const std::string path = std::filesystem::absolute(requested, ec).string();
  {
    std::lock_guard<std::mutex> lock(status_mu_);
    if (status_.active) return Status::Error("record: already recording to " + status_.path);
  }
  if (std::filesystem::exists(path, ec))
    return Status::Error("record: " + path + " exists; a recording never overwrites a file (choose another name)");
  // Frames a failed recording left in the tap go nowhere, not into this one.
  WaitForTaken();
  io::mcap::WriterOptions options = io::SessionWriterOptions();
  options.exclusive = true;
  auto w = io::SessionWriter::Create(path, rig_, options);
  if (!w) return Status::Error("record: cannot write " + path + ": " + w.message());
  {
    std::lock_guard<std::mutex> wl(writer_mu_);
    writer_ = std::move(*w);
  }
  {
    std::lock_guard<std::mutex> lock(status_mu_);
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
    std::lock_guard<std::mutex> lock(status_mu_);
    if (!status_.active)
      return Status::Error(status_.error.empty() ? "record: not recording"
                                                 : "record: not recording (the last recording ended: " +
                                                       status_.error + ")");
  }
  tap_->SetActive(false);  // after it, the capture thread adds nothing
  WaitForTaken();
  // And the audio that arrived by now: a whole pass of the recorder's loop
  // that began after this point drains it.
  const uint64_t pass = passes_.load();
  while (thread_.joinable() && passes_.load() < pass + 2) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  Status closed = Status::Ok();
  {
    std::lock_guard<std::mutex> wl(writer_mu_);
    if (writer_) closed = writer_->Close();
    writer_.reset();
  }
  std::lock_guard<std::mutex> lock(status_mu_);
  status_.active = false;
  status_.dropped = tap_->dropped() - base_dropped_;
  if (!closed) status_.error = "record: closing " + status_.path + ": " + closed.message();
  if (!status_.error.empty()) return Status::Error(status_.error);
  return status_;
}

RecordingStatus Recorder::status() const {
  std::lock_guard<std::mutex> lock(status_mu_);
  RecordingStatus s = status_;
  if (s.active) s.dropped = tap_->dropped() - base_dropped_;
  return s;
}

void Recorder::Fail(const std::string& error) {
  // Recorder thread, writer_mu_ held. The tap stops taking frames at once;
  // what was written stays readable (the file is closed, without summary
  // if the disk is full).
  tap_->Deactivate();
  if (writer_) (void)writer_->Close();
  writer_.reset();
  std::lock_guard<std::mutex> lock(status_mu_);
  status_.error = error;
  status_.active = false;
  status_.dropped = tap_->dropped() - base_dropped_;
}

void Recorder::Count(uint64_t RecordingStatus::*counter) {
  std::lock_guard<std::mutex> lock(status_mu_);
  ++(status_.*counter);
}

void Recorder::WriteSideChannels() {
  if (!audio_) return;
  io::AudioBlock block;
  while (audio_->TakeAudio(&block)) {
    std::lock_guard<std::mutex> wl(writer_mu_);
    if (!writer_) continue;
    if (Status s = writer_->WriteAudio(block); !s) {
      Fail("record: writing " + path() + ": " + s.message());
    } else {
      Count(&RecordingStatus::audio_blocks);
    }
  }
  io::TranscriptEntry entry;
  while (audio_->TakeTranscript(&entry)) {
    std::lock_guard<std::mutex> wl(writer_mu_);
    if (!writer_) continue;
    if (Status s = writer_->WriteTranscript(entry); !s) {
      Fail("record: writing " + path() + ": " + s.message());
    } else {
      Count(&RecordingStatus::transcript_entries);
    }
  }
}

std::string Recorder::path() const {
  std::lock_guard<std::mutex> lock(status_mu_);
  return status_.path;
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
      // Only this thread writes; the control thread takes writer_mu_ just to
      // open or close the file, and status readers never take it.
      std::lock_guard<std::mutex> wl(writer_mu_);
      if (writer_) {
        if (item.slot >= 0) {
          if (Status s = writer_->WriteFrame(tap_->frame(item.slot)); !s) {
            Fail("record: writing " + path() + ": " + s.message());
          } else {
            Count(&RecordingStatus::frames);
          }
        } else if (Status s = writer_->WriteTrigger(item.trigger); !s) {
          Fail("record: writing " + path() + ": " + s.message());
        } else {
          Count(&RecordingStatus::triggers);
        }
      }
    }
    if (item.slot >= 0) tap_->Release(item.slot);
    handled_.fetch_add(1);
  }
}

}  // namespace articula::daemon
