#include "pipeline/io/proto_schema.h"

#include <set>

#include <google/protobuf/descriptor.pb.h>

namespace articula::io {

namespace {

void Add(const google::protobuf::FileDescriptor* file, std::set<std::string>* seen,
         google::protobuf::FileDescriptorSet* set) {
  if (!seen->insert(file->name()).second) return;
  for (int i = 0; i < file->dependency_count(); ++i) Add(file->dependency(i), seen, set);
  file->CopyTo(set->add_file());  // dependencies first, as protoc orders them
}

}  // namespace

std::string FileDescriptorSetOf(const google::protobuf::Descriptor* descriptor) {
  google::protobuf::FileDescriptorSet set;
  std::set<std::string> seen;
  Add(descriptor->file(), &seen, &set);
  return set.SerializeAsString();
}

Expected<uint16_t> AddProtobufChannel(mcap::Writer* writer, const google::protobuf::Descriptor* d,
                                      const std::string& topic) {
  auto schema = writer->AddSchema(d->full_name(), "protobuf", FileDescriptorSetOf(d));
  if (!schema) return schema.status();
  return writer->AddChannel(*schema, topic, "protobuf");
}

}  // namespace articula::io
