// articulad's optional live registration stage: the 3D frames the output
// stage hands over are registered to one reference face
// (reg::SequenceRegistrar, the policy `articula register` uses too) on the
// stage's own thread, and each result goes to a sink (the daemon publishes
// it on the "registration" topic).
//
// Rate adaptation, as in decode: registration takes about as much CPU per
// 3D frame as the 25 ms between them allow beside decoding
// (docs/PERFORMANCE.md), so it may fall behind. Offer copies the
// depth field into a free slot of a small preallocated pool and pushes the
// slot's index on an SPSC ring; it never waits, so depth and mesh
// publishing never slow down for registration. The stage takes the newest
// waiting frame and hands the older ones back unregistered, counted
// (dropped_behind); a frame that finds every slot in use is counted the
// same way. Every 3D frame offered is registered, dropped or failed, or
// still in the stage.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "daemon/depth_item.h"
#include "daemon/latency_window.h"
#include "daemon/slot_pool.h"
#include "daemon/spsc_ring.h"
#include "pipeline/register/registration.h"
#include "pipeline/register/sequence_registrar.h"

namespace articula::daemon {

struct RegistrationStageOptions {
  reg::RegistrationOptions registration;
  // Depth copies: one being registered, the others waiting. With 3, a
  // frame finds no free slot only when one registration takes longer than
  // two 3D frame periods (50 ms).
  int slots = 3;
  // The stage's thread runs at this nice value (0..19; Linux nices
  // threads one by one), so that on a busy machine capture, decode and
  // depth/mesh publishing take the CPU first and registration the rest:
  // its drops are counted, a late depth field is not.
  int nice = 10;
  // Every frame registered, in order (lossless replay): Offer waits for a
  // free slot instead of dropping, and nothing waiting is skipped, so the
  // results are `articula register`'s on the same frames.
  bool lossless = false;
  bool IsValid(std::string* error) const;
};

// One registered 3D frame, valid during the sink's call.
struct RegisteredItem {
  const reg::FrameRegistration* registration = nullptr;
  sync::FrameIdentity id;
  int64_t last_frame_arrival_ns = 0;  // host monotonic clock
};
// Called on the stage's thread for each registered 3D frame, in order. The
// latency recorded is from the group's last camera frame to its return.
using RegistrationSink = std::function<void(const RegisteredItem&)>;

struct RegistrationStatus {
  uint64_t offered = 0, registered = 0, dropped_behind = 0, failed = 0, reacquired = 0;
  uint64_t in_stage = 0;   // offered - the others: waiting or being registered
  std::string last_error;  // why the last failed frame failed
  // Over the last 4096 registered frames.
  double latency_p50_ms = 0, latency_p99_ms = 0, latency_max_ms = 0;
  double compute_p50_ms = 0, compute_p99_ms = 0;  // markers, pose, flow: the registration itself
};

class RegistrationStage {
 public:
  // The stage owns the reference. `size`: the depth fields' (camera) size,
  // so that the copies are allocated here, once.
  static Expected<std::unique_ptr<RegistrationStage>> Create(reg::ReferenceFace reference,
                                                             const RegistrationStageOptions& options, cv::Size size,
                                                             RegistrationSink sink);
  ~RegistrationStage();  // Finish
  RegistrationStage(const RegistrationStage&) = delete;
  RegistrationStage& operator=(const RegistrationStage&) = delete;

  const reg::ReferenceFace& reference() const { return reference_; }
  const reg::RegistrationOptions& registration_options() const { return options_.registration; }

  // Starts the stage's thread and returns once it has warmed up (the
  // reference registered to itself), so the first live frame pays nothing.
  void Start();
  // The output thread only; never waits (unless lossless): the field is
  // copied into a free slot, or counted dropped when every slot is in use.
  void Offer(const DepthItem& item);
  // After the last Offer: the newest waiting frame is registered (older ones
  // dropped, counted), then the thread ends. Idempotent.
  void Finish();
  RegistrationStatus status() const;

 private:
  using Job = DepthItem;
  RegistrationStage(reg::ReferenceFace reference, const RegistrationStageOptions& options, cv::Size size,
                    RegistrationSink sink);
  void WarmUp();
  void Run();
  bool Step();  // false when nothing was waiting
  void Fail(const Status& s);

  reg::ReferenceFace reference_;  // the Registrar keeps a reference to it: the stage never moves
  RegistrationStageOptions options_;
  RegistrationSink sink_;
  SlotPool<Job> jobs_;
  SpscRing<int> waiting_;
  reg::SequenceRegistrar registrar_;
  reg::FrameRegistration result_;  // reused: its buffers grow once
  std::thread thread_;
  std::atomic<bool> finishing_{false};
  bool started_ = false, joined_ = false;
  std::atomic<uint64_t> offered_{0}, registered_{0}, dropped_behind_{0}, failed_{0}, reacquired_{0};
  mutable std::mutex mu_;  // the stage thread and status readers only, never the output thread
  std::string last_error_;
  LatencyWindow latency_, compute_;  // the last 4096 registered frames
};

}  // namespace articula::daemon
