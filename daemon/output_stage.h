// What becomes of each 3D frame after decode, on the dataflow's output
// thread and in order: offered to live registration (first, so that it
// starts while depth and mesh are encoded and sent; it only copies the
// field or counts a drop), published as a depth field, meshed and published
// as a mesh. And what becomes of each registered frame, on the registration
// stage's thread: published in its compact form, then, with a viseme space,
// projected into it and published on "viseme" (the same thread, so the two
// topics keep their order). A failed send is counted; the first is
// reported through `on_error` (the daemon's log).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>

#include "articula/stream.pb.h"
#include "daemon/depth_item.h"
#include "daemon/latency_window.h"
#include "daemon/mesh_stage.h"
#include "daemon/publisher.h"
#include "daemon/registration_stage.h"
#include "pipeline/model/viseme_projector.h"

namespace articula::daemon {

class OutputStage {
 public:
  using ErrorSink = std::function<void(const Status&)>;
  // registration may be null (the stage is off), and viseme (no viseme
  // space; it needs registration). All must outlive this.
  OutputStage(Publisher* publisher, MeshStage* mesh, RegistrationStage* registration, ErrorSink on_error,
              model::VisemeProjector* viseme = nullptr)
      : publisher_(publisher), mesh_(mesh), registration_(registration), viseme_(viseme),
        on_error_(std::move(on_error)) {}

  // On the output thread before the source starts: the mesh stage's and
  // the publisher's buffers allocated at their largest (every pixel of a
  // `size` field valid), and this thread's TBB arena started.
  void WarmUp(cv::Size size);
  // The dataflow's sink: one decoded 3D frame.
  void Process(const DepthItem& item);
  // The registration stage's sink: one registered 3D frame (and its
  // viseme projection).
  void PublishRegistered(const RegisteredItem& item);
  uint64_t errors() const { return errors_.load(); }
  // The projection's own time per frame (not the send), any thread.
  LatencySummary viseme_compute() const { return viseme_compute_.Summary(); }

 private:
  void Fail(const Status& s);
  void PublishViseme(const RegisteredItem& item);
  Publisher* publisher_;
  MeshStage* mesh_;
  RegistrationStage* registration_;
  model::VisemeProjector* viseme_;
  ErrorSink on_error_;
  std::atomic<uint64_t> errors_{0};
  // The registration thread's: reused, so a frame's projection and message
  // reuse the buffers the first one grew.
  model::VisemeProjection projection_;
  proto::VisemeFrame viseme_message_;
  LatencyWindow viseme_compute_;
};

}  // namespace articula::daemon
