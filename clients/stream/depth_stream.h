// The subscriber's side of articulad's depth topic (docs/FORMATS.md, "Depth
// field on the wire"): receiving one ZeroMQ multipart message, and turning
// it back into its header and depth field. `articula subscribe` and the
// daemon's tests use it; the Python client will do the same in Python.
#pragma once

#include <string>
#include <vector>

#include "articula/stream.pb.h"
#include "pipeline/core/depth_field.h"
#include "pipeline/core/status.h"

namespace articula::stream {

// The parts of the next multipart message on `socket` (a ZeroMQ socket), or
// none within timeout_ms.
std::vector<std::string> ReceiveMessage(void* socket, int timeout_ms);

// [topic, DepthFieldHeader, depth payload, texture payload?] to the header
// and the field; the error says what does not fit.
Status DecodeDepthMessage(const std::vector<std::string>& parts, proto::DepthFieldHeader* header, DepthField* depth);

}  // namespace articula::stream
