// What becomes of each 3D frame after decode, on the dataflow's output
// thread and in order: offered to live registration (first, so that it
// starts while depth and mesh are encoded and sent; it only copies the
// field or counts a drop), published as a depth field, meshed and published
// as a mesh. And what becomes of each registered frame, on the registration
// stage's thread: published in its compact form. A failed send is counted;
// the first is reported through `on_error` (the daemon's log).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>

#include "daemon/depth_item.h"
#include "daemon/mesh_stage.h"
#include "daemon/publisher.h"
#include "daemon/registration_stage.h"

namespace articula::daemon {

class OutputStage {
 public:
  using ErrorSink = std::function<void(const Status&)>;
  // registration may be null (the stage is off). All must outlive this.
  OutputStage(Publisher* publisher, MeshStage* mesh, RegistrationStage* registration, ErrorSink on_error)
      : publisher_(publisher), mesh_(mesh), registration_(registration), on_error_(std::move(on_error)) {}

  // On the output thread before the source starts: the mesh stage's and
  // the publisher's buffers allocated at their largest (every pixel of a
  // `size` field valid), and this thread's TBB arena started.
  void WarmUp(cv::Size size);
  // The dataflow's sink: one decoded 3D frame.
  void Process(const DepthItem& item);
  // The registration stage's sink: one registered 3D frame.
  void PublishRegistered(const RegisteredItem& item);
  uint64_t errors() const { return errors_.load(); }

 private:
  void Fail(const Status& s);
  Publisher* publisher_;
  MeshStage* mesh_;
  RegistrationStage* registration_;
  ErrorSink on_error_;
  std::atomic<uint64_t> errors_{0};
};

}  // namespace articula::daemon
