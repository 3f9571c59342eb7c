#include "daemon/output_stage.h"

#include <chrono>

#include "articula/registration.pb.h"
#include "pipeline/register/registration_proto.h"

namespace articula::daemon {

void OutputStage::Fail(const Status& s) {
  if (errors_.fetch_add(1) == 0 && on_error_) on_error_(s);
}

void OutputStage::WarmUp(cv::Size size) {
  mesh_->WarmUp(size);
  // A plane 500 mm ahead, every pixel valid, grey noise: the largest
  // payloads a field of this size gives.
  DepthField depth;
  depth.points_mm.create(size);
  depth.texture.create(size);
  depth.valid.create(size);
  depth.proj_column.create(size);
  depth.quality.create(size);
  cv::randu(depth.texture, 0, 256);
  depth.valid.setTo(1);
  depth.proj_column.setTo(0);
  depth.quality.setTo(1);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
      depth.points_mm(y, x) = cv::Vec3f(static_cast<float>(x - size.width / 2), static_cast<float>(y - size.height / 2),
                                        500.0f + static_cast<float>(depth.texture(y, x)) * 0.01f);
  if (Status s = publisher_->WarmUp(depth, mesh_->Build(depth)); !s && on_error_) on_error_(s);
}

void OutputStage::Process(const DepthItem& item) {
  if (registration_) registration_->Offer(item);
  Status s = publisher_->PublishDepth(item, item.id.index);
  if (s && publisher_->mesh_enabled() && publisher_->streaming())
    s = publisher_->PublishMesh(mesh_->Build(item.depth), item, item.id.index, mesh_->step());
  if (!s) Fail(s);
}

void OutputStage::PublishRegistered(const RegisteredItem& item) {
  proto::RegisteredFrame m =
      reg::FrameToProto(registration_->reference(), *item.registration, 0, item.id, /*compact=*/true);
  m.set_last_frame_arrival_ns(item.last_frame_arrival_ns);
  if (Status s = publisher_->PublishRegistration(&m); !s) Fail(s);
  if (viseme_) PublishViseme(item);
}

void OutputStage::PublishViseme(const RegisteredItem& item) {
  if (!publisher_->streaming()) return;  // nothing would be sent
  const reg::FrameRegistration& r = *item.registration;
  const auto t0 = std::chrono::steady_clock::now();
  // The registration's own float shape (reference head frame), not the
  // compact message's rounded displacements: nothing re-serialised.
  const size_t n = r.vertex_valid.size();
  Status s = r.shape.size() == 3 * n ? viseme_->Project(r.shape.data(), r.vertex_valid.data(), n, &projection_)
                                     : Status::Error("viseme: the registered frame's shape does not fit its vertices");
  if (!s) return Fail(s);
  proto::VisemeFrame& m = viseme_message_;
  m.set_schema_version(1);
  m.set_frame_index(item.id.index);
  m.set_first_sequence(item.id.first_sequence);
  m.set_time_ns(item.id.sensor_time_ns);
  m.mutable_coordinates()->Clear();  // keeps its capacity
  m.mutable_coordinates()->Add(projection_.coordinates.data(),
                               projection_.coordinates.data() + projection_.coordinates.size());
  if (projection_.cluster >= 0) {
    m.set_nearest_phone(viseme_->phone(projection_.cluster));
    m.set_nearest_viseme(viseme_->viseme(projection_.cluster));
  } else {
    m.clear_nearest_phone();
    m.clear_nearest_viseme();
  }
  m.set_distance(projection_.distance);
  m.set_missing_vertices(static_cast<uint32_t>(projection_.missing_vertices));
  m.set_shape_vertices(static_cast<uint32_t>(viseme_->shape_vertices()));
  m.set_last_frame_arrival_ns(item.last_frame_arrival_ns);
  viseme_compute_.Add(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  if (Status e = publisher_->PublishViseme(&m); !e) Fail(e);
}

}  // namespace articula::daemon
