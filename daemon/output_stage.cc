#include "daemon/output_stage.h"

#include "articula/registration.pb.h"
#include "pipeline/register/registration_proto.h"

namespace articula::daemon {

void OutputStage::Fail(const Status& s) {
  if (errors_.fetch_add(1) == 0 && on_error_) on_error_(s);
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
}

}  // namespace articula::daemon
