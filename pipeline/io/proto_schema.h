// The MCAP schema of a protobuf message type: its fully qualified name and a
// binary FileDescriptorSet holding its file and every file it imports.
#pragma once

#include <string>

#include <google/protobuf/descriptor.h>

namespace articula::io {

std::string FileDescriptorSetOf(const google::protobuf::Descriptor* descriptor);

}  // namespace articula::io
