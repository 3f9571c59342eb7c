#include "pipeline/sim/rig_simulator.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "pipeline/sim/default_rig.h"

namespace articula::sim {

namespace {

uint64_t Mix(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

}  // namespace

Expected<std::unique_ptr<RigSimulator>> RigSimulator::Create(const RigSimulatorOptions& options_in,
                                                             const HeadScript* head_script) {
  RigSimulatorOptions options = options_in;
  if (options.calibration.camera_size.empty()) options.calibration = DefaultRigCalibration();
  if (Status s = options.calibration.Validate(); !s) return Status::Error("rig calibration: " + s.message());
  if (!(options.frame_rate_hz > 0 && options.frame_rate_hz <= 10000))
    return Status::Error("frame rate must be in (0, 10000] Hz");
  if (!(options.projector_defocus_px >= 0 && options.projector_defocus_px <= 20))
    return Status::Error("projector defocus must be 0-20 projector pixels");
  const RenderOptions& r = options.render;
  if (!(r.read_noise >= 0 && r.shot_noise >= 0 && r.ambient >= 0 && r.projector_gain > 0 && r.gamma > 0))
    return Status::Error("render options: noise and ambient must be >= 0, gain and gamma > 0");
  options.codec.projector_size = options.calibration.projector_size;
  if (!head_script) return Status::Error("no head script to film");
  std::unique_ptr<RigSimulator> sim(new RigSimulator(options, head_script));
  auto codec = codec::CreateCodec(options.codec);
  if (!codec) return Status::Error(codec.message());
  for (const cv::Mat1b& p : (*codec)->GeneratePatterns()) {
    cv::Mat1b blurred;
    if (options.projector_defocus_px > 0)
      cv::GaussianBlur(p, blurred, cv::Size(), options.projector_defocus_px, options.projector_defocus_px,
                       cv::BORDER_REPLICATE);
    else
      blurred = p.clone();
    sim->patterns_.emplace_back(blurred);
  }
  return sim;
}

RigSimulator::RigSimulator(const RigSimulatorOptions& options, const HeadScript* head_script)
    : options_(options), head_script_(head_script), builder_(head_) {
  renderer_ = std::make_unique<HeadRenderer>(options_.calibration, options_.render);
  if (!renderer_->pinhole()) truth_renderer_ = std::make_unique<HeadRenderer>(options_.calibration, options_.render);
}

double RigSimulator::GroupTimeS(int64_t group) const {
  return group < 0 ? 0.0 : (GroupTimeNs(static_cast<uint64_t>(group)) - options_.start_time_ns) * 1e-9;
}

io::RigDescription RigSimulator::Description(const std::string& rig_id) const {
  io::RigDescription d;
  d.rig_id = rig_id;
  d.calibration = options_.calibration;
  d.codec = options_.codec;
  d.sync.patterns.mode = sync::PatternAssignerOptions::Mode::kTrigger;
  d.sync.patterns.pattern_count = pattern_count();
  d.sync.patterns.frame_period_ns = frame_period_ns();
  d.sync.sequence_origin = 0;
  return d;
}

int64_t RigSimulator::FrameTimeNs(uint64_t index) const {
  return options_.start_time_ns + std::llround(static_cast<double>(index) * 1e9 / options_.frame_rate_hz);
}

int64_t RigSimulator::GroupTimeNs(uint64_t group) const {
  const uint64_t n = patterns_.size();
  return FrameTimeNs(group * n + n / 2);
}

std::shared_ptr<const HeightMap> RigSimulator::KeyMap(int64_t group) {
  auto it = key_maps_.find(group);
  if (it != key_maps_.end()) return it->second;
  // Keep the few nearest this group.
  while (key_maps_.size() > 3) {
    auto far = key_maps_.begin();
    for (auto i = key_maps_.begin(); i != key_maps_.end(); ++i)
      if (std::abs(i->first - group) > std::abs(far->first - group)) far = i;
    key_maps_.erase(far);
  }
  auto map = builder_.Build(head_script_->At(GroupTimeS(group)).head);
  key_maps_[group] = map;
  return map;
}

const FrameGeometry& RigSimulator::KeyGeometry(int64_t group) {
  auto it = key_geometry_.find(group);
  if (it != key_geometry_.end()) return *it->second;
  // Keep at most four, evicting the farthest from this group: never its
  // neighbours, which the in-between frames hold references to.
  while (key_geometry_.size() > 3) {
    auto far = key_geometry_.begin();
    for (auto i = key_geometry_.begin(); i != key_geometry_.end(); ++i)
      if (std::abs(i->first - group) > std::abs(far->first - group)) far = i;
    if (std::abs(far->first - group) <= 1) break;
    spare_geometry_ = std::move(far->second);
    key_geometry_.erase(far);
  }
  auto g = spare_geometry_ ? std::move(spare_geometry_) : std::make_unique<FrameGeometry>();
  renderer_->TraceGeometry(Scene(head_script_->At(GroupTimeS(group)), KeyMap(group)), g.get());
  return *(key_geometry_[group] = std::move(g));
}

HeadFrameScene RigSimulator::Scene(const ScenePose& pose, std::shared_ptr<const HeightMap> map) const {
  HeadFrameScene scene;
  scene.head.map = std::move(map);
  scene.head.cam_from_head_rotation = pose.cam_from_head_rotation;
  scene.head.cam_from_head_translation_mm = pose.cam_from_head_translation_mm;
  scene.wall_z_mm = options_.wall_z_mm;
  return scene;
}

void RigSimulator::RenderFrame(uint64_t index, CameraFrame* frame) {
  const int n = pattern_count(), m = n / 2;
  // The batch holding this frame: with motion, the n frames after one
  // reference instant up to and including the next (pair g0: frames
  // g0 n + m + 1 ... (g0 + 1) n + m); without, its pattern group.
  int64_t batch = 0, slot = 0;
  if (options_.motion_within_group) {
    const int64_t from = static_cast<int64_t>(index) - m - 1;
    batch = from >= 0 ? from / n : -1;
    slot = from - batch * n;
  } else {
    batch = static_cast<int64_t>(index / n);
    slot = static_cast<int64_t>(index % n);
  }
  if (!batch_ready_ || batch != batch_) RenderBatch(batch);
  batch_images_[static_cast<size_t>(slot)].copyTo(frame->image);
  frame->sequence = index;
  frame->pattern_index = static_cast<int>(index % n);
  frame->sensor_time_ns = FrameTimeNs(index);
  frame->host_time_ns = frame->sensor_time_ns + options_.host_latency_ns +
                        static_cast<int64_t>(Mix(options_.seed * 31 + index) % 100000);
}

void RigSimulator::RenderBatch(int64_t batch) {
  const int n = pattern_count(), m = n / 2;
  batch_images_.resize(static_cast<size_t>(n));
  std::vector<HeadFrameScene> scenes(static_cast<size_t>(n));
  std::vector<HeadRenderer::BetweenFrame> frames;
  const auto add = [&](int64_t index, double w, bool trace_edges) {
    HeadRenderer::BetweenFrame f;
    f.w = w;
    f.scene = &scenes[frames.size()];
    f.pattern = &patterns_[static_cast<size_t>(index % n)];
    f.seed = Mix(options_.seed ^ Mix(static_cast<uint64_t>(index)));
    f.image = &batch_images_[frames.size()];
    f.trace_edges = trace_edges;
    frames.push_back(f);
  };
  if (!options_.motion_within_group) {
    // Every frame of the group shows its reference instant.
    const FrameGeometry& key = KeyGeometry(batch);
    for (int j = 0; j < n; ++j) add(batch * n + j, 1.0, false);
    renderer_->RenderBetween(key, key, frames.data(), n);
  } else {
    // Both instants' geometry first (they may evict older maps).
    const FrameGeometry& a = KeyGeometry(batch);
    const FrameGeometry& b = KeyGeometry(batch + 1);
    // The face of each in-between frame: the two instants' maps
    // interpolated (all in one pass).
    if (between_maps_.size() < static_cast<size_t>(n)) between_maps_.resize(static_cast<size_t>(n));
    std::vector<double> ws;
    std::vector<HeightMap*> maps;
    for (int k = 0; k + 1 < n; ++k) {
      std::shared_ptr<HeightMap>& map = between_maps_[static_cast<size_t>(k)];
      if (!map || map.use_count() > 1) map = std::make_shared<HeightMap>();
      if (batch * n + m + 1 + k < 0) continue;
      ws.push_back(static_cast<double>(k + 1) / n);
      maps.push_back(map.get());
    }
    LerpHeightMaps(*KeyMap(batch), *KeyMap(batch + 1), ws.data(), maps.data(), static_cast<int>(maps.size()));
    for (int k = 0; k < n; ++k) {
      const int64_t index = batch * n + m + 1 + k;
      if (index < 0) {  // before the session's first frame (batch -1)
        frames.push_back({});
        continue;
      }
      const double w = static_cast<double>(k + 1) / n;
      if (k == n - 1) {  // the next reference instant itself
        add(index, w, false);
        continue;
      }
      const double t = (FrameTimeNs(static_cast<uint64_t>(index)) - options_.start_time_ns) * 1e-9;
      scenes[frames.size()] = Scene(head_script_->At(t), between_maps_[static_cast<size_t>(k)]);
      add(index, w, true);
    }
    // The slots before the session's start hold no frame.
    const auto first = std::find_if(frames.begin(), frames.end(), [](const auto& f) { return f.image != nullptr; });
    renderer_->RenderBetween(a, b, &*first, static_cast<int>(frames.end() - first));
  }
  traced_per_frame_ = renderer_->last_traced_pixels() / n;
  batch_ = batch;
  batch_ready_ = true;
}

void RigSimulator::RenderTruth(uint64_t group, GroupTruth* truth) {
  const double t = (GroupTimeNs(group) - options_.start_time_ns) * 1e-9;
  truth->group = group;
  truth->time_ns = GroupTimeNs(group);
  truth->pose = head_script_->At(t);
  if (renderer_->pinhole()) {
    renderer_->TruthFromGeometry(KeyGeometry(static_cast<int64_t>(group)), &truth->truth);
  } else {
    const HeadFrameScene scene = Scene(truth->pose, KeyMap(static_cast<int64_t>(group)));
    truth_renderer_->RenderTruth(scene, &truth->truth);
  }
  const cv::Matx33d& k = options_.calibration.camera_matrix;
  const cv::Mat3f& points = truth->truth.truth.points_mm;
  truth->markers.clear();
  for (const cv::Vec2d& m : head_.markers()) {
    MarkerTruth mt;
    const cv::Vec3d h = head_.SkinToHead(m, truth->pose.head);
    mt.point_mm = truth->pose.cam_from_head_rotation * h + truth->pose.cam_from_head_translation_mm;
    mt.pixel = cv::Point2d(k(0, 0) * mt.point_mm[0] / mt.point_mm[2] + k(0, 2), k(1, 1) * mt.point_mm[1] / mt.point_mm[2] + k(1, 2));
    const int px = static_cast<int>(std::lround(mt.pixel.x)), py = static_cast<int>(std::lround(mt.pixel.y));
    // Visible when the surface the camera sees at the marker's pixel is the
    // marker (within a pixel's footprint, ~0.5 mm, plus the map's sampling).
    if (px >= 0 && py >= 0 && px < points.cols && py < points.rows)
      mt.visible = cv::norm(cv::Vec3d(points(py, px)) - mt.point_mm) < 1.0;
    truth->markers.push_back(mt);
  }
}

}  // namespace articula::sim
