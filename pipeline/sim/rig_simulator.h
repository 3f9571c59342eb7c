// The virtual rig: a 200 Hz camera filming the talking head while the
// projector cycles through the codec's patterns, frame by frame, with the
// ground truth of every 3D frame (pattern group).
//
// Time: camera frame i is exposed at start + i / rate. Group g holds frames
// g N .. g N + N - 1 (N the codec's pattern count); its reference instant,
// the time of its ground truth, is that of its middle frame g N + N / 2.
//
// Motion within a group. The scene is traced exactly at the groups'
// reference instants (40 Hz for 5 patterns): face shape, rigid pose,
// shadows. A frame in between is a fraction w of the way from one reference
// instant to the next; a pixel that sees the same kind of surface at both
// (same material, lit or not, depth within 3 mm) gets the interpolated
// geometry (projector coordinates, shading), the rest (edges passing: the
// lips' margins, silhouettes, shadow borders) is traced exactly at the
// frame's own instant, on the face shape interpolated between the two
// (LerpHeightMaps) with the rigid pose of that instant. Speech moves the face
// at under 15 Hz, so interpolating over T = 25 ms errs by a T^2 / 8 for an
// acceleration a: under 0.1 mm for the lips' ~1 m/s^2, under 0.4 mm at the
// jaw's peak ~5 m/s^2. With motion_within_group false every frame of a group
// shows the scene of the group's reference instant (the static control).
//
// Frames are rendered in batches, all those that share two reference
// instants at once (one pass over their geometry; RenderFrame returns the
// asked one from the batch): the N frames after one instant up to and
// including the next, or, without motion, a group.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <map>
#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "pipeline/codec/codec_factory.h"
#include "pipeline/core/calibration.h"
#include "pipeline/core/camera_frame.h"
#include "pipeline/core/status.h"
#include "pipeline/io/session.h"
#include "pipeline/sim/head_height_map.h"
#include "pipeline/sim/head_renderer.h"
#include "pipeline/sim/head_script.h"

namespace articula::sim {

struct RigSimulatorOptions {
  Calibration calibration;       // empty camera_size: DefaultRigCalibration()
  codec::CodecOptions codec;     // projector_size is taken from the calibration
  RenderOptions render;
  double frame_rate_hz = 200;
  bool motion_within_group = true;
  double wall_z_mm = 680;
  // Projector defocus: the patterns are blurred by a Gaussian of this sigma
  // (projector pixels) before they are projected.
  double projector_defocus_px = 1.0;
  int64_t start_time_ns = 0;
  int64_t host_latency_ns = 1'500'000;  // camera to host, plus 0-100 us jitter
  uint64_t seed = 1;
};

struct MarkerTruth {
  cv::Vec3d point_mm;  // camera frame
  cv::Point2d pixel;   // on the pinhole grid of Kc
  bool visible = false;
};

struct GroupTruth {
  uint64_t group = 0;
  int64_t time_ns = 0;      // the reference instant
  ScenePose pose;
  HeadTruth truth;
  std::vector<MarkerTruth> markers;  // in HeadModel::markers() order
};

class RigSimulator {
 public:
  static Expected<std::unique_ptr<RigSimulator>> Create(const RigSimulatorOptions& options,
                                                        const HeadScript* head_script);
  int pattern_count() const { return static_cast<int>(patterns_.size()); }
  const Calibration& calibration() const { return options_.calibration; }
  const codec::CodecOptions& codec() const { return options_.codec; }
  // The rig as a session describes it: calibration, codec, and pattern sync
  // from the projector's triggers (one per frame, as RenderFrame's tags),
  // frames numbered from sequence 0.
  io::RigDescription Description(const std::string& rig_id) const;
  int64_t frame_period_ns() const { return std::llround(1e9 / options_.frame_rate_hz); }
  const HeadModel& head() const { return head_; }
  int64_t FrameTimeNs(uint64_t index) const;
  int64_t GroupTimeNs(uint64_t group) const;

  // Camera frame `index`; fastest when called in order (warm starts).
  void RenderFrame(uint64_t index, CameraFrame* frame);
  // The ground truth of group `group` at its reference instant.
  void RenderTruth(uint64_t group, GroupTruth* truth);
  // Pixels per frame traced exactly rather than interpolated (the mean over
  // the frames rendered with the last).
  int64_t traced_pixels() const { return traced_per_frame_; }

 private:
  RigSimulator(const RigSimulatorOptions& options, const HeadScript* head_script);
  std::shared_ptr<const HeightMap> KeyMap(int64_t group);
  const FrameGeometry& KeyGeometry(int64_t group);
  double GroupTimeS(int64_t group) const;  // clamped to the session start
  HeadFrameScene Scene(const ScenePose& pose, std::shared_ptr<const HeightMap> map) const;
  // Renders the frames of one batch (see RenderFrame) into batch_images_:
  // they are rendered together, in one pass over the geometry they share.
  void RenderBatch(int64_t batch);

  RigSimulatorOptions options_;
  const HeadScript* head_script_;
  HeadModel head_;
  HeightMapBuilder builder_;
  std::vector<PreparedPattern> patterns_;  // defocused
  std::unique_ptr<HeadRenderer> renderer_, truth_renderer_;
  std::map<int64_t, std::shared_ptr<const HeightMap>> key_maps_;
  std::map<int64_t, std::unique_ptr<FrameGeometry>> key_geometry_;
  std::unique_ptr<FrameGeometry> spare_geometry_;  // an evicted one, refilled next
  std::vector<std::shared_ptr<HeightMap>> between_maps_;  // per in-between frame of a batch, refilled
  std::vector<cv::Mat1b> batch_images_;
  int64_t batch_ = 0, traced_per_frame_ = 0;
  bool batch_ready_ = false;
};

}  // namespace articula::sim
