// The MCAP schema of a protobuf message type: its fully qualified name and a
// binary FileDescriptorSet holding its file and every file it imports.
#pragma once

#include <string>

#include <google/protobuf/descriptor.h>

#include "pipeline/core/status.h"
#include "pipeline/io/mcap_writer.h"

namespace articula::io {

std::string FileDescriptorSetOf(const google::protobuf::Descriptor* descriptor);

// A channel on `topic` for protobuf messages of one type, its schema added
// to the file.
Expected<uint16_t> AddProtobufChannel(mcap::Writer* writer, const google::protobuf::Descriptor* descriptor,
                                      const std::string& topic);
template <typename Proto>
Expected<uint16_t> AddProtobufChannel(mcap::Writer* writer, const std::string& topic) {
  return AddProtobufChannel(writer, Proto::descriptor(), topic);
}

}  // namespace articula::io
