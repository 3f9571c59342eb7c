// Registering a sequence of 3D frames to one reference face: the policy the
// live stage and `articula register` share. Markers are found by matching
// the reference's constellation in the first frame (AcquireMarkers), and
// again whenever tracking follows fewer rigid markers than
// options.min_rigid_followed; a frame whose registration fails is tried
// once more with markers found afresh in it. A frame that still fails is
// reported; the next one may register.
#pragma once

#include <cstdint>
#include <memory>

#include "pipeline/core/depth_field.h"
#include "pipeline/core/status.h"
#include "pipeline/register/registration.h"

namespace articula::reg {

class SequenceRegistrar {
 public:
  // `reference` must outlive this object.
  SequenceRegistrar(const ReferenceFace& reference, const RegistrationOptions& options)
      : reference_(reference), options_(options) {}

  // The next frame of the sequence, in order.
  Status Register(const DepthField& depth, FrameRegistration* out);
  // Times the markers were found afresh after the first frame.
  uint64_t reacquired() const { return reacquired_; }

 private:
  Status Acquire(const DepthField& depth);

  const ReferenceFace& reference_;
  RegistrationOptions options_;
  std::unique_ptr<Registrar> registrar_;
  uint64_t reacquired_ = 0;
};

}  // namespace articula::reg
