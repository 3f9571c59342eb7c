#include "pipeline/register/sequence_registrar.h"

namespace articula::reg {

Status SequenceRegistrar::Acquire(const DepthField& depth) {
  auto markers = AcquireMarkers(reference_, depth, options_);
  if (!markers) return Status::Error("markers not found afresh: " + markers.message());
  if (!registrar_) {
    registrar_ = std::make_unique<Registrar>(reference_, options_, std::move(*markers));
  } else {
    registrar_->Restart(std::move(*markers));
  }
  return Status::Ok();
}

Status SequenceRegistrar::Register(const DepthField& depth, FrameRegistration* out) {
  Status s = Status::Ok();
  if (!registrar_) {
    s = Acquire(depth);
  } else if (registrar_->rigid_markers_followed() < options_.min_rigid_followed) {
    s = Acquire(depth);
    if (s) ++reacquired_;
  }
  if (s) s = registrar_->Register(depth, out);
  if (!s && registrar_) {
    // Lost: find the markers afresh in this frame and try once more.
    if (Acquire(depth)) {
      ++reacquired_;
      s = registrar_->Register(depth, out);
    }
  }
  return s;
}

}  // namespace articula::reg
