// A spec-compliant MCAP writer: messages go into zstd-compressed chunks with
// message indexes; schemas and channels are written to the data section as
// soon as they are added (so a file cut short still has them); Close() writes
// Data End, a summary (schemas, channels, statistics, chunk, attachment and
// metadata indexes, grouped, with summary offsets) and the footer, with every
// CRC the spec defines. Each finished chunk is flushed to the OS, so a crash
// loses at most the chunk being filled.
#pragma once

#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "pipeline/core/status.h"
#include "pipeline/io/mcap_records.h"

namespace articula::io::mcap {

struct WriterOptions {
  std::string compression = "zstd";    // "zstd", "lz4" (frame format) or "" (none)
  size_t chunk_size = 1 << 20;         // uncompressed bytes per chunk
  int zstd_level = 3;
  std::string profile;                 // Header profile ("" = none)
  std::string library = "articula";
  bool exclusive = false;              // fail when the file exists (never overwrite it)
  bool IsValid(std::string* error) const;
};

class Writer {
 public:
  // Creates (truncates) the file and writes magic and header.
  static Expected<std::unique_ptr<Writer>> Open(const std::string& path, const WriterOptions& options);
  ~Writer();  // closes the file if Close() was not called (summary included)

  Expected<uint16_t> AddSchema(const std::string& name, const std::string& encoding, const std::string& data);
  Expected<uint16_t> AddChannel(uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                                const std::map<std::string, std::string>& metadata = {});
  // Messages should come in log_time order.
  Status WriteMessage(uint16_t channel_id, uint32_t sequence, uint64_t log_time, uint64_t publish_time,
                      std::string_view data);
  Status WriteAttachment(const Attachment& attachment);
  Status WriteMetadata(const Metadata& metadata);
  // Ends the current chunk (a recorder may call this on a timer).
  Status FlushChunk();
  Status Close();

  uint64_t message_count() const { return message_count_; }

 private:
  Writer() = default;
  Status WriteRecord(uint8_t opcode, const std::string& content);
  Status WriteBytes(std::string_view bytes);

  std::string path_;
  WriterOptions options_;
  FILE* file_ = nullptr;
  uint64_t offset_ = 0;
  uint32_t data_crc_ = 0;     // over everything written up to Data End
  uint32_t summary_crc_ = 0;  // over the summary section, for the footer
  bool in_summary_ = false;
  bool closed_ = false;
  std::string error_;

  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  // Open chunk.
  std::string chunk_records_;
  uint64_t chunk_start_time_ = 0, chunk_end_time_ = 0;
  bool chunk_has_messages_ = false;
  std::map<uint16_t, std::vector<std::pair<uint64_t, uint64_t>>> chunk_index_entries_;  // channel -> (time, offset)
  // Summary material.
  std::string chunk_indexes_, attachment_indexes_, metadata_indexes_;
  uint64_t message_count_ = 0, message_start_time_ = 0, message_end_time_ = 0;
  uint32_t chunk_count_ = 0, attachment_count_ = 0, metadata_count_ = 0;
  std::map<uint16_t, uint64_t> channel_message_counts_;
};

}  // namespace articula::io::mcap
