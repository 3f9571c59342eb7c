#include "pipeline/io/mcap_writer.h"

#include <zlib.h>
#include <lz4frame.h>
#include <zstd.h>

#include <cerrno>
#include <cstring>
#include <limits>

namespace articula::io::mcap {

uint32_t Crc32(uint32_t crc, std::string_view bytes) {
  // zlib's crc32 takes uInt lengths; feed large buffers in pieces.
  const char* p = bytes.data();
  size_t n = bytes.size();
  uLong c = crc;
  while (n > 0) {
    const uInt step = static_cast<uInt>(std::min<size_t>(n, 1u << 30));
    c = crc32(c, reinterpret_cast<const Bytef*>(p), step);
    p += step;
    n -= step;
  }
  return static_cast<uint32_t>(c);
}

namespace {

// Record framing: opcode, u64 length, content.
void AppendRecord(std::string* out, uint8_t opcode, const std::string& content) {
  Encoder e(out);
  e.U8(opcode);
  e.U64(content.size());
  e.Raw(content.data(), content.size());
}

std::string SchemaContent(const Schema& s) {
  std::string c;
  Encoder e(&c);
  e.U16(s.id);
  e.Str(s.name);
  e.Str(s.encoding);
  e.Bytes32(s.data);
  return c;
}

std::string ChannelContent(const Channel& ch) {
  std::string c;
  Encoder e(&c);
  e.U16(ch.id);
  e.U16(ch.schema_id);
  e.Str(ch.topic);
  e.Str(ch.message_encoding);
  e.StrMap(ch.metadata);
  return c;
}

}  // namespace

bool WriterOptions::IsValid(std::string* error) const {
  if (compression != "zstd" && compression != "lz4" && compression != "") {
    if (error) *error = "mcap writer: compression must be \"zstd\", \"lz4\" or \"\", got \"" + compression + "\"";
    return false;
  }
  if (chunk_size < 1024) {
    if (error) *error = "mcap writer: chunk_size must be at least 1024 bytes";
    return false;
  }
  return true;
}

Expected<std::unique_ptr<Writer>> Writer::Open(const std::string& path, const WriterOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) return Status::Error(error);
  std::unique_ptr<Writer> w(new Writer());
  w->path_ = path;
  w->options_ = options;
  // "x": O_EXCL, so a file that appears between a caller's check and here
  // is not overwritten either.
  w->file_ = std::fopen(path.c_str(), options.exclusive ? "wbx" : "wb");
  if (!w->file_) return Status::Error(path + ": cannot create file (" + std::strerror(errno) + ")");
  std::string header;
  Encoder e(&header);
  e.Str(options.profile);
  e.Str(options.library);
  if (Status s = w->WriteBytes(std::string_view(kMagic, 8)); !s) return s;
  if (Status s = w->WriteRecord(kHeader, header); !s) return s;
  return w;
}

Writer::~Writer() {
  if (!closed_ && file_) (void)Close();
}

Status Writer::WriteBytes(std::string_view bytes) {
  if (!error_.empty()) return Status::Error(error_);
  if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size()) {
    error_ = path_ + ": write failed (" + std::strerror(errno) + ")";
    return Status::Error(error_);
  }
  data_crc_ = Crc32(data_crc_, bytes);
  if (in_summary_) summary_crc_ = Crc32(summary_crc_, bytes);
  offset_ += bytes.size();
  return Status::Ok();
}

Status Writer::WriteRecord(uint8_t opcode, const std::string& content) {
  std::string head;
  Encoder e(&head);
  e.U8(opcode);
  e.U64(content.size());
  if (Status s = WriteBytes(head); !s) return s;
  return WriteBytes(content);
}

Expected<uint16_t> Writer::AddSchema(const std::string& name, const std::string& encoding, const std::string& data) {
  if (closed_) return Status::Error(path_ + ": writer is closed");
  if (schemas_.size() >= 65534) return Status::Error(path_ + ": too many schemas");
  Schema s{static_cast<uint16_t>(schemas_.size() + 1), name, encoding, data};
  if (Status st = WriteRecord(kSchema, SchemaContent(s)); !st) return st;
  schemas_.push_back(std::move(s));
  return schemas_.back().id;
}

Expected<uint16_t> Writer::AddChannel(uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                                      const std::map<std::string, std::string>& metadata) {
  if (closed_) return Status::Error(path_ + ": writer is closed");
  if (schema_id > schemas_.size()) return Status::Error(path_ + ": channel " + topic + " refers to unknown schema");
  if (channels_.size() >= 65535) return Status::Error(path_ + ": too many channels");
  Channel c{static_cast<uint16_t>(channels_.size()), schema_id, topic, message_encoding, metadata};
  if (Status st = WriteRecord(kChannel, ChannelContent(c)); !st) return st;
  channels_.push_back(std::move(c));
  return channels_.back().id;
}

Status Writer::WriteMessage(uint16_t channel_id, uint32_t sequence, uint64_t log_time, uint64_t publish_time,
                            std::string_view data) {
  if (closed_) return Status::Error(path_ + ": writer is closed");
  if (channel_id >= channels_.size()) return Status::Error(path_ + ": message on unknown channel " + std::to_string(channel_id));
  if (!error_.empty()) return Status::Error(error_);
  const uint64_t offset = chunk_records_.size();
  Encoder e(&chunk_records_);
  e.U8(kMessage);
  e.U64(2 + 4 + 8 + 8 + data.size());
  e.U16(channel_id);
  e.U32(sequence);
  e.U64(log_time);
  e.U64(publish_time);
  e.Raw(data.data(), data.size());
  chunk_index_entries_[channel_id].emplace_back(log_time, offset);
  if (!chunk_has_messages_) {
    chunk_start_time_ = chunk_end_time_ = log_time;
    chunk_has_messages_ = true;
  }
  chunk_start_time_ = std::min(chunk_start_time_, log_time);
  chunk_end_time_ = std::max(chunk_end_time_, log_time);
  if (message_count_ == 0) message_start_time_ = message_end_time_ = log_time;
  message_start_time_ = std::min(message_start_time_, log_time);
  message_end_time_ = std::max(message_end_time_, log_time);
  ++message_count_;
  ++channel_message_counts_[channel_id];
  if (chunk_records_.size() >= options_.chunk_size) return FlushChunk();
  return Status::Ok();
}

Status Writer::FlushChunk() {
  if (chunk_records_.empty()) return Status::Ok();
  std::string compressed;
  std::string_view payload = chunk_records_;
  if (options_.compression == "zstd") {
    compressed.resize(ZSTD_compressBound(chunk_records_.size()));
    const size_t n = ZSTD_compress(compressed.data(), compressed.size(), chunk_records_.data(), chunk_records_.size(),
                                   options_.zstd_level);
    if (ZSTD_isError(n)) return Status::Error(path_ + ": zstd compression failed: " + ZSTD_getErrorName(n));
    compressed.resize(n);
    payload = compressed;
  } else if (options_.compression == "lz4") {
    // The LZ4 frame format (lz4frame.h), as MCAP requires; 64 KiB blocks.
    LZ4F_preferences_t prefs{};
    prefs.frameInfo.blockSizeID = LZ4F_max64KB;
    prefs.frameInfo.contentSize = chunk_records_.size();
    compressed.resize(LZ4F_compressFrameBound(chunk_records_.size(), &prefs));
    const size_t n = LZ4F_compressFrame(compressed.data(), compressed.size(), chunk_records_.data(),
                                        chunk_records_.size(), &prefs);
    if (LZ4F_isError(n)) return Status::Error(path_ + ": lz4 compression failed: " + LZ4F_getErrorName(n));
    compressed.resize(n);
    payload = compressed;
  }
  const uint64_t start = chunk_has_messages_ ? chunk_start_time_ : 0, end = chunk_has_messages_ ? chunk_end_time_ : 0;
  std::string content;
  Encoder e(&content);
  e.U64(start);
  e.U64(end);
  e.U64(chunk_records_.size());
  e.U32(Crc32(0, chunk_records_));
  e.Str(options_.compression);
  e.Bytes64(payload);
  const uint64_t chunk_offset = offset_;
  if (Status s = WriteRecord(kChunk, content); !s) return s;
  const uint64_t chunk_length = offset_ - chunk_offset;

  // Message indexes, one per channel with messages in the chunk.
  const uint64_t index_start = offset_;
  std::map<uint16_t, uint64_t> index_offsets;
  for (const auto& [channel, entries] : chunk_index_entries_) {
    std::string idx;
    Encoder ie(&idx);
    ie.U16(channel);
    ie.U32(static_cast<uint32_t>(entries.size() * 16));
    for (const auto& [time, off] : entries) {
      ie.U64(time);
      ie.U64(off);
    }
    index_offsets[channel] = offset_;
    if (Status s = WriteRecord(kMessageIndex, idx); !s) return s;
  }
  const uint64_t index_length = offset_ - index_start;

  std::string rec;
  Encoder r(&rec);
  r.U64(start);
  r.U64(end);
  r.U64(chunk_offset);
  r.U64(chunk_length);
  uint32_t map_len = static_cast<uint32_t>(index_offsets.size() * 10);
  r.U32(map_len);
  for (const auto& [channel, off] : index_offsets) {
    r.U16(channel);
    r.U64(off);
  }
  r.U64(index_length);
  r.Str(options_.compression);
  r.U64(payload.size());
  r.U64(chunk_records_.size());
  AppendRecord(&chunk_indexes_, kChunkIndex, rec);

  ++chunk_count_;
  chunk_records_.clear();
  chunk_index_entries_.clear();
  chunk_has_messages_ = false;
  if (std::fflush(file_) != 0) return Status::Error(path_ + ": flush failed (" + std::strerror(errno) + ")");
  return Status::Ok();
}

Status Writer::WriteAttachment(const Attachment& a) {
  if (closed_) return Status::Error(path_ + ": writer is closed");
  std::string content;
  Encoder e(&content);
  e.U64(a.log_time);
  e.U64(a.create_time);
  e.Str(a.name);
  e.Str(a.media_type);
  e.Bytes64(a.data);
  e.U32(Crc32(0, content));
  const uint64_t offset = offset_;
  if (Status s = WriteRecord(kAttachment, content); !s) return s;
  std::string rec;
  Encoder r(&rec);
  r.U64(offset);
  r.U64(offset_ - offset);
  r.U64(a.log_time);
  r.U64(a.create_time);
  r.U64(a.data.size());
  r.Str(a.name);
  r.Str(a.media_type);
  AppendRecord(&attachment_indexes_, kAttachmentIndex, rec);
  ++attachment_count_;
  return Status::Ok();
}

Status Writer::WriteMetadata(const Metadata& m) {
  if (closed_) return Status::Error(path_ + ": writer is closed");
  std::string content;
  Encoder e(&content);
  e.Str(m.name);
  e.StrMap(m.entries);
  const uint64_t offset = offset_;
  if (Status s = WriteRecord(kMetadata, content); !s) return s;
  std::string rec;
  Encoder r(&rec);
  r.U64(offset);
  r.U64(offset_ - offset);
  r.Str(m.name);
  AppendRecord(&metadata_indexes_, kMetadataIndex, rec);
  ++metadata_count_;
  return Status::Ok();
}

Status Writer::Close() {
  if (closed_) return Status::Ok();
  Status status = FlushChunk();
  if (status) {
    std::string de;
    Encoder(&de).U32(data_crc_);
    status = WriteRecord(kDataEnd, de);
  }
  // Summary: groups by opcode, each followed by nothing; then summary offsets.
  const uint64_t summary_start = offset_;
  in_summary_ = true;  // WriteBytes now also runs the summary CRC
  std::vector<std::tuple<uint8_t, uint64_t, uint64_t>> groups;
  auto group = [&](uint8_t opcode, const std::string& bytes) {
    if (!status || bytes.empty()) return;
    const uint64_t start = offset_;
    status = WriteBytes(bytes);
    groups.emplace_back(opcode, start, offset_ - start);
  };
  std::string schemas, channels, stats;
  for (const Schema& sc : schemas_) AppendRecord(&schemas, kSchema, SchemaContent(sc));
  for (const Channel& ch : channels_) AppendRecord(&channels, kChannel, ChannelContent(ch));
  {
    std::string c;
    Encoder e(&c);
    e.U64(message_count_);
    e.U16(static_cast<uint16_t>(schemas_.size()));
    e.U32(static_cast<uint32_t>(channels_.size()));
    e.U32(attachment_count_);
    e.U32(metadata_count_);
    e.U32(chunk_count_);
    e.U64(message_count_ ? message_start_time_ : 0);
    e.U64(message_count_ ? message_end_time_ : 0);
    e.U32(static_cast<uint32_t>(channel_message_counts_.size() * 10));
    for (const auto& [ch, n] : channel_message_counts_) {
      e.U16(ch);
      e.U64(n);
    }
    AppendRecord(&stats, kStatistics, c);
  }
  group(kSchema, schemas);
  group(kChannel, channels);
  group(kStatistics, stats);
  group(kChunkIndex, chunk_indexes_);
  group(kAttachmentIndex, attachment_indexes_);
  group(kMetadataIndex, metadata_indexes_);
  const uint64_t summary_offset_start = offset_;
  for (const auto& [opcode, start, length] : groups) {
    if (!status) break;
    std::string c;
    Encoder e(&c);
    e.U8(opcode);
    e.U64(start);
    e.U64(length);
    status = WriteRecord(kSummaryOffset, c);
  }
  if (status) {
    // Footer CRC: from summary_start through the footer's summary offsets.
    std::string footer_head;
    Encoder e(&footer_head);
    e.U8(kFooter);
    e.U64(8 + 8 + 4);
    e.U64(summary_start);
    e.U64(summary_offset_start);
    const uint32_t crc = Crc32(summary_crc_, footer_head);
    std::string tail = footer_head;
    Encoder(&tail).U32(crc);
    status = WriteBytes(tail);
    if (status) status = WriteBytes(std::string_view(kMagic, 8));
  }
  closed_ = true;
  if (std::fclose(file_) != 0 && status) status = Status::Error(path_ + ": close failed (" + std::strerror(errno) + ")");
  file_ = nullptr;
  return status;
}

}  // namespace articula::io::mcap
