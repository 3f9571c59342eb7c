// Registration results as protobuf messages (proto/articula/registration.proto):
// what `articula register` writes to its channels and articulad publishes.
#pragma once

#include <string>

#include "articula/registration.pb.h"
#include "pipeline/register/registration.h"
#include "pipeline/sync/frame_identity.h"

namespace articula::reg {

proto::RegistrationReference ReferenceToProto(const ReferenceFace& reference, const RegistrationOptions& options,
                                              const std::string& session, uint64_t frame_index);
// Files carry the full shape; `compact` (articulad) carries int16
// displacements from the reference vertices instead (unit_mm each).
proto::RegisteredFrame FrameToProto(const ReferenceFace& reference, const FrameRegistration& frame,
                                    uint32_t session_index, const sync::FrameIdentity& id, bool compact,
                                    double unit_mm = 0.01);
proto::RegistrationCrop CropToProto(const ReferenceFace& reference, const cv::Mat1b& crop, uint32_t frames);

}  // namespace articula::reg
