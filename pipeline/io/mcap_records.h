// MCAP (mcap.dev) record layer shared by the writer and the reader: opcodes,
// little-endian encoding of the primitive types, and the record structs.
// Written by hand: no Debian package implements MCAP in C++.
#pragma once

#include <cstdint>
#include <cstring>
#include <map>
#include <string>
#include <string_view>

namespace articula::io::mcap {

inline constexpr char kMagic[8] = {'\x89', 'M', 'C', 'A', 'P', '0', '\r', '\n'};

enum Opcode : uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

struct Schema {
  uint16_t id = 0;
  std::string name, encoding, data;
};

struct Channel {
  uint16_t id = 0;
  uint16_t schema_id = 0;
  std::string topic, message_encoding;
  std::map<std::string, std::string> metadata;
};

struct Message {
  uint16_t channel_id = 0;
  uint32_t sequence = 0;
  uint64_t log_time = 0, publish_time = 0;
  std::string_view data;  // valid during the visitor call only
};

struct Attachment {
  uint64_t log_time = 0, create_time = 0;
  std::string name, media_type, data;
};

struct Metadata {
  std::string name;
  std::map<std::string, std::string> entries;
};

// Appends little-endian primitives to a byte string.
class Encoder {
 public:
  explicit Encoder(std::string* out) : out_(out) {}
  void U8(uint8_t v) { out_->push_back(static_cast<char>(v)); }
  void U16(uint16_t v) { Raw(&v, 2); }
  void U32(uint32_t v) { Raw(&v, 4); }
  void U64(uint64_t v) { Raw(&v, 8); }
  void Str(std::string_view s) {
    U32(static_cast<uint32_t>(s.size()));
    out_->append(s);
  }
  void Bytes32(std::string_view s) { Str(s); }
  void Bytes64(std::string_view s) {
    U64(s.size());
    out_->append(s);
  }
  void StrMap(const std::map<std::string, std::string>& m) {
    uint32_t len = 0;
    for (const auto& [k, v] : m) len += static_cast<uint32_t>(8 + k.size() + v.size());
    U32(len);
    for (const auto& [k, v] : m) {
      Str(k);
      Str(v);
    }
  }
  void Raw(const void* p, size_t n) { out_->append(static_cast<const char*>(p), n); }  // little-endian host

 private:
  std::string* out_;
};

// Reads little-endian primitives from a byte range; every read is bounds-
// checked and a failed read leaves ok() false (records are then rejected).
class Decoder {
 public:
  Decoder(const char* p, size_t n) : p_(p), end_(p + n) {}
  bool ok() const { return ok_; }
  size_t remaining() const { return static_cast<size_t>(end_ - p_); }
  const char* pos() const { return p_; }
  uint8_t U8() { uint8_t v = 0; Raw(&v, 1); return v; }
  uint16_t U16() { uint16_t v = 0; Raw(&v, 2); return v; }
  uint32_t U32() { uint32_t v = 0; Raw(&v, 4); return v; }
  uint64_t U64() { uint64_t v = 0; Raw(&v, 8); return v; }
  std::string_view View(uint64_t n) {
    if (!ok_ || n > remaining()) {
      ok_ = false;
      return {};
    }
    std::string_view v(p_, n);
    p_ += n;
    return v;
  }
  std::string Str() { return std::string(View(U32())); }
  std::string_view Bytes64() { return View(U64()); }
  std::map<std::string, std::string> StrMap() {
    std::map<std::string, std::string> m;
    const std::string_view block = View(U32());
    Decoder d(block.data(), block.size());
    while (ok_ && d.ok() && d.remaining() > 0) {
      std::string k = d.Str();
      std::string v = d.Str();
      if (d.ok()) m.emplace(std::move(k), std::move(v));
    }
    if (!d.ok()) ok_ = false;
    return m;
  }
  void Raw(void* out, size_t n) {
    if (!ok_ || n > remaining()) {
      ok_ = false;
      std::memset(out, 0, n);
      return;
    }
    std::memcpy(out, p_, n);
    p_ += n;
  }

 private:
  const char* p_;
  const char* end_;
  bool ok_ = true;
};

// CRC-32 (IEEE, as zlib's crc32) continued from `crc`.
uint32_t Crc32(uint32_t crc, std::string_view bytes);

}  // namespace articula::io::mcap
