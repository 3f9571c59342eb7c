#include "clients/stream/depth_stream.h"

#include <cstdint>

#include <zmq.h>

#include "pipeline/io/depth_encoding.h"

namespace articula::stream {

std::vector<std::string> ReceiveMessage(void* socket, int timeout_ms) {
  zmq_pollitem_t item{socket, 0, ZMQ_POLLIN, 0};
  if (zmq_poll(&item, 1, timeout_ms) <= 0) return {};
  std::vector<std::string> parts;
  int more = 1;
  while (more) {
    zmq_msg_t m;
    zmq_msg_init(&m);
    if (zmq_msg_recv(&m, socket, 0) < 0) break;
    parts.emplace_back(static_cast<const char*>(zmq_msg_data(&m)), zmq_msg_size(&m));
    zmq_msg_close(&m);
    size_t size = sizeof more;
    zmq_getsockopt(socket, ZMQ_RCVMORE, &more, &size);
  }
  return parts;
}

Status DecodeDepthMessage(const std::vector<std::string>& parts, proto::DepthFieldHeader* h, DepthField* depth) {
  if (parts.size() < 3) return Status::Error("a message of " + std::to_string(parts.size()) + " parts, expected 3 or 4");
  if (!h->ParseFromString(parts[1])) return Status::Error("a header that is not a DepthFieldHeader");
  if (h->depth_bytes() != parts[2].size() || (h->texture_bytes() > 0) != (parts.size() > 3) ||
      (parts.size() > 3 && h->texture_bytes() != parts[3].size()))
    return Status::Error("payload sizes that differ from the header's");
  const io::DepthEncoding e{static_cast<int>(h->width()), static_cast<int>(h->height()), h->z_unit_mm(),
                            h->fx(), h->fy(), h->cx(), h->cy()};
  const std::vector<uint8_t> z(parts[2].begin(), parts[2].end());
  if (parts.size() > 3) {
    const std::vector<uint8_t> t(parts[3].begin(), parts[3].end());
    return io::DecodeDepth(e, z, &t, depth);
  }
  return io::DecodeDepth(e, z, nullptr, depth);
}

}  // namespace articula::stream
