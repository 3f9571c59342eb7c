// Reads MCAP files front to back, so it works on files cut short by a crash
// as well as on complete ones. Chunks are decompressed (zstd, lz4 frames or none) and
// their CRCs checked; a chunk cut by the end of the file is decompressed as
// far as its bytes go (zstd and lz4 yield whole blocks: up to 128 KiB, 64 KiB of records) and
// every complete message recovered is delivered. What was lost is said in one
// warning. The summary is not needed and not trusted for
// reading; its presence (with the footer and closing magic) marks the file
// complete.
#pragma once

#include <atomic>
#include <istream>
#include <string>
#include <vector>

#include "pipeline/core/status.h"
#include "pipeline/io/mcap_records.h"

namespace articula::io::mcap {

class Visitor {
 public:
  virtual ~Visitor() = default;
  virtual void OnSchema(const Schema&) {}
  virtual void OnChannel(const Channel&) {}
  virtual void OnMessage(const Message&) {}
  virtual void OnAttachment(const Attachment&) {}
  virtual void OnMetadata(const Metadata&) {}
};

struct ReadResult {
  bool complete = false;       // footer and closing magic found
  uint64_t messages = 0;       // messages delivered
  uint64_t file_size = 0;
  std::string profile, library;
  std::string warning;         // empty when nothing was lost
  bool cancelled = false;      // ReadOptions::cancel ended the read
};

struct ReadOptions {
  // Skip chunks (their schemas, channels and messages) without reading them:
  // a fast pass over metadata, attachments and data-section records.
  bool skip_chunks = false;
  // Checked before each record: when it becomes true the read ends there
  // (Ok, result.cancelled set), e.g. a replay source being stopped.
  const std::atomic<bool>* cancel = nullptr;
  // Read from this stream, rewound, instead of opening the path (which then
  // only names the file in messages): a replay that loops keeps its file
  // open, so running out of descriptors cannot end it.
  std::istream* opened = nullptr;
};

// Fails (nothing readable) on a missing file, a file that is not MCAP, or one
// cut before its header ends.
Expected<ReadResult> ReadFile(const std::string& path, Visitor* visitor, const ReadOptions& options = {});

}  // namespace articula::io::mcap
