#include "daemon/publisher.h"

#include <cerrno>
#include <chrono>
#include <algorithm>
#include <cstring>

#include <zmq.h>

#include "articula/registration.pb.h"
#include "articula/stream.pb.h"

namespace articula::daemon {

namespace {

constexpr char kDepthTopic[] = "depth";
constexpr char kMeshTopic[] = "mesh";
constexpr char kStatusTopic[] = "status";
constexpr char kRegistrationTopic[] = "registration";
constexpr char kReferenceTopic[] = "registration_reference";

// A subscription to `prefix` receives `topic` (ZeroMQ matches by prefix).
bool Receives(const std::string& prefix, const char* topic) { return std::string(topic).rfind(prefix, 0) == 0; }

int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}


}  // namespace

Expected<std::unique_ptr<Publisher>> Publisher::Create(const PublisherOptions& options, const Calibration& calibration) {
  if (options.send_hwm < 1) return Status::Error("publisher: send_hwm must be at least 1");
  if (!(options.z_unit_mm > 0)) return Status::Error("publisher: z_unit_mm must be positive");
  std::unique_ptr<Publisher> p(new Publisher());
  p->options_ = options;
  p->texture_ = options.texture;
  p->mesh_ = options.mesh;
  const cv::Matx33d& k = calibration.camera_matrix;
  p->encoding_ = {calibration.camera_size.width, calibration.camera_size.height, options.z_unit_mm,
                  k(0, 0), k(1, 1), k(0, 2), k(1, 2)};
  auto socket = BoundSocket::Bind(ZMQ_XPUB, options.endpoint, "publisher", [&](void* socket) {
    const int hwm = options.send_hwm, verbose = 1;
    zmq_setsockopt(socket, ZMQ_XPUB_VERBOSE, &verbose, sizeof verbose);  // every subscriber's, not only the first
    zmq_setsockopt(socket, ZMQ_SNDHWM, &hwm, sizeof hwm);
  });
  if (!socket) return socket.status();
  p->bound_ = std::move(*socket);
  p->socket_ = p->bound_->get();
  return p;
}

Publisher::~Publisher() = default;

Status Publisher::Send(const void* data, size_t size, bool more) {
  // ZMQ_DONTWAIT: never block (a PUB socket drops rather than waits anyway).
  if (zmq_send(socket_, data, size, ZMQ_DONTWAIT | (more ? ZMQ_SNDMORE : 0)) < 0 && zmq_errno() != EAGAIN)
    return Status::Error("publisher: send on " + endpoint() + ": " + ZmqError());
  return Status::Ok();
}

Status Publisher::PublishDepth(const DepthItem& item, uint64_t frame_index) {
  if (!streaming_.load()) return Status::Ok();
  if (Status s = encoder_.EncodeDepth(item.depth, encoding_, &depth_payload_); !s) return s;
  const bool texture = texture_.load() && !item.depth.texture.empty();
  if (texture)
    if (Status s = encoder_.EncodeTexture(item.depth.texture, &texture_payload_); !s) return s;
  proto::DepthFieldHeader h;
  h.set_schema_version(1);
  h.set_rig_id(options_.rig_id);
  h.set_publish_sequence(depth_sequence_.load());
  h.set_frame_index(frame_index);
  h.set_first_sequence(item.id.first_sequence);
  h.set_last_frame_arrival_ns(item.last_host_time_ns);
  h.set_published_ns(NowNs());
  h.set_width(static_cast<uint32_t>(encoding_.width));
  h.set_height(static_cast<uint32_t>(encoding_.height));
  h.set_z_unit_mm(encoding_.z_unit_mm);
  h.set_fx(encoding_.fx);
  h.set_fy(encoding_.fy);
  h.set_cx(encoding_.cx);
  h.set_cy(encoding_.cy);
  h.set_depth_bytes(depth_payload_.size());
  h.set_texture_bytes(texture ? texture_payload_.size() : 0);
  h.SerializeToString(&header_bytes_);
  std::lock_guard<std::mutex> lock(mu_);
  if (Status s = Send(kDepthTopic, sizeof kDepthTopic - 1, true); !s) return s;
  if (Status s = Send(header_bytes_.data(), header_bytes_.size(), true); !s) return s;
  if (Status s = Send(depth_payload_.data(), depth_payload_.size(), texture); !s) return s;
  if (texture)
    if (Status s = Send(texture_payload_.data(), texture_payload_.size(), false); !s) return s;
  ++depth_sequence_;
  return Status::Ok();
}

Status Publisher::PublishMesh(const Mesh& mesh, const DepthItem& item, uint64_t frame_index, int step) {
  if (!streaming_.load() || !mesh_.load()) return Status::Ok();
  faces_.resize(3 * static_cast<size_t>(mesh.FaceCount()));
  std::memcpy(faces_.data(), mesh.faces.data(), faces_.size() * sizeof(uint32_t));  // indices are >= 0
  const size_t vertex_bytes = mesh.vertices_mm.size() * sizeof(Eigen::Vector3f);
  const size_t grey_bytes = options_.mesh_grey ? mesh.grey.size() : 0;
  proto::MeshHeader h;
  h.set_schema_version(1);
  h.set_rig_id(options_.rig_id);
  h.set_publish_sequence(mesh_sequence_.load());
  h.set_frame_index(frame_index);
  h.set_first_sequence(item.id.first_sequence);
  h.set_last_frame_arrival_ns(item.last_host_time_ns);
  h.set_published_ns(NowNs());
  h.set_step(static_cast<uint32_t>(step));
  h.set_vertex_count(static_cast<uint32_t>(mesh.VertexCount()));
  h.set_face_count(static_cast<uint32_t>(mesh.FaceCount()));
  h.set_vertex_bytes(vertex_bytes);
  h.set_grey_bytes(grey_bytes);
  h.set_face_bytes(faces_.size() * sizeof(uint32_t));
  h.SerializeToString(&mesh_header_bytes_);
  std::lock_guard<std::mutex> lock(mu_);
  if (Status s = Send(kMeshTopic, sizeof kMeshTopic - 1, true); !s) return s;
  if (Status s = Send(mesh_header_bytes_.data(), mesh_header_bytes_.size(), true); !s) return s;
  if (Status s = Send(mesh.vertices_mm.data(), vertex_bytes, true); !s) return s;
  if (grey_bytes > 0)
    if (Status s = Send(mesh.grey.data(), grey_bytes, true); !s) return s;
  if (Status s = Send(faces_.data(), faces_.size() * sizeof(uint32_t), false); !s) return s;
  ++mesh_sequence_;
  return Status::Ok();
}

int Publisher::PollSubscriptions() {
  std::lock_guard<std::mutex> lock(mu_);
  char buf[64];
  for (;;) {
    const int n = zmq_recv(socket_, buf, sizeof buf, ZMQ_DONTWAIT);
    if (n < 0) break;
    // [1, topic...] subscribes, [0, topic...] unsubscribes (an empty topic:
    // everything); anything else a peer sends (an empty message, say) is
    // not a subscription and is ignored.
    if (n < 1 || buf[0] != 1) continue;
    const std::string topic(buf + 1, static_cast<size_t>(std::min(n, static_cast<int>(sizeof buf)) - 1));
    const bool registration = !reference_bytes_.empty();
    const bool data = Receives(topic, kDepthTopic) || Receives(topic, kMeshTopic) ||
                      (registration && Receives(topic, kRegistrationTopic));
    if (data) ++subscriptions_;
    // Sent at once: ZeroMQ has installed the subscriber's filter when its
    // subscription reaches us, so this reaches it (and any other subscriber
    // to it again, which is harmless: the reference never changes).
    if (registration && Receives(topic, kReferenceTopic)) {
      if (Status s = Send(kReferenceTopic, sizeof kReferenceTopic - 1, true); !s) continue;
      if (Status s = Send(reference_bytes_.data(), reference_bytes_.size(), false); !s) continue;
      ++references_sent_;
    }
  }
  return subscriptions_;
}

void Publisher::SetRegistrationReference(std::string bytes) {
  std::lock_guard<std::mutex> lock(mu_);
  reference_bytes_ = std::move(bytes);
}

Status Publisher::PublishRegistration(proto::RegisteredFrame* frame) {
  if (!streaming_.load()) return Status::Ok();
  std::lock_guard<std::mutex> lock(mu_);
  frame->set_publish_sequence(registration_sequence_.load());
  frame->set_published_ns(NowNs());
  frame->SerializeToString(&registration_bytes_);
  if (Status s = Send(kRegistrationTopic, sizeof kRegistrationTopic - 1, true); !s) return s;
  if (Status s = Send(registration_bytes_.data(), registration_bytes_.size(), false); !s) return s;
  ++registration_sequence_;
  return Status::Ok();
}

Status Publisher::PublishStatus(proto::DaemonStatus* status) {
  std::lock_guard<std::mutex> lock(mu_);
  status->set_publish_sequence(status_sequence_.load());
  status->SerializeToString(&status_bytes_);
  if (Status s = Send(kStatusTopic, sizeof kStatusTopic - 1, true); !s) return s;
  if (Status s = Send(status_bytes_.data(), status_bytes_.size(), false); !s) return s;
  ++status_sequence_;
  return Status::Ok();
}

}  // namespace articula::daemon
