#include "daemon/daemon.h"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <optional>

#include "drivers/open_source.h"
#include "pipeline/io/proto_schema.h"
#include "pipeline/reconstruct/session_depth.h"
#include "pipeline/register/registration_proto.h"

namespace articula::daemon {

namespace {

using Clock = std::chrono::steady_clock;

Clock::duration Seconds(double s) { return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s)); }

int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
}

// The registration reference the config names: its session's 3D frame,
// reconstructed with that session's rig description and made a reference
// face. Errors name the config field at fault.
Expected<reg::ReferenceFace> LoadReference(const Config& config, const io::RigDescription& source_rig,
                                           const reg::RegistrationOptions& options) {
  const std::string& path = config.registration_reference;
  auto rig = reconstruct::ReadRig(path);
  if (!rig) return Status::Error("registration_reference: " + rig.message());
  // Markers and depth grid must be the source's: the registrar follows the
  // reference's markers in the live frames' pixels.
  const Calibration& a = rig->calibration;
  const Calibration& b = source_rig.calibration;
  std::string differs;
  if (a.camera_size != b.camera_size) differs = "camera size";
  else if (cv::norm(a.camera_matrix - b.camera_matrix) > 1e-9) differs = "camera matrix";
  if (!differs.empty())
    return Status::Error("registration_reference: " + path + " was recorded on another rig than the source (" +
                         differs + " differ); the reference must come from the source's camera");
  auto depth = reconstruct::ReadDepthFrame(path, *rig, Triangulator::Options(),
                                       static_cast<uint64_t>(config.registration_frame));
  if (!depth) return Status::Error("registration_frame: " + depth.message());
  auto reference = reg::MakeReference(*depth, a.camera_matrix, options);
  if (!reference)
    return Status::Error("registration_reference: " + path + " 3D frame " + std::to_string(config.registration_frame) +
                         ": not usable as a reference: " + reference.message());
  return reference;
}

}  // namespace

std::string FreeRecordingName(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return path;
  const std::filesystem::path p(path);
  for (int k = 2;; ++k) {
    std::filesystem::path candidate = p.parent_path() / (p.stem().string() + "-" + std::to_string(k) + p.extension().string());
    if (!std::filesystem::exists(candidate, ec)) return candidate.string();
  }
}

Expected<std::unique_ptr<Daemon>> Daemon::Create(const Config& config, bool check_only) {
  if (Status s = Validate(config); !s) return Status::Error("config: " + s.message());
  std::unique_ptr<Daemon> d(new Daemon());
  d->config_ = config;
  drivers::SourceOptions source;
  source.kind = config.source;
  source.lossless = config.lossless;
  source.rig_id = config.rig_id;
  source.codec = config.codec;
  source.sim_seed = static_cast<uint64_t>(config.sim_seed);
  source.sim_seconds = config.sim_seconds;
  source.replay_path = config.replay_path;
  source.replay_rate = config.replay_rate;
  source.replay_loop = config.replay_loop;
  auto opened = drivers::OpenSource(source);
  if (!opened) return Status::Error(config.source == "sim" ? "config: " + opened.message() : opened.message());
  d->source_ = std::move(*opened);
  d->rig_ = d->source_->rig();
  d->source_name_ = config.source == "sim" ? "sim" : config.replay_path;
  {
    codec::CodecOptions codec_options = d->rig_.codec;
    codec_options.projector_size = d->rig_.calibration.projector_size;
    auto codec = codec::CreateCodec(codec_options);
    if (!codec) return Status::Error((config.source == "sim" ? "config: " : "replay_path: the session's codec: ") +
                                     codec.message());
    d->pattern_count_ = (*codec)->PatternCount();
  }

  MeshStageOptions mesh_options;
  mesh_options.step = config.mesh_step;
  std::string error;
  if (!mesh_options.IsValid(&error)) return Status::Error("config: " + error);
  d->mesh_ = std::make_unique<MeshStage>(mesh_options);
  d->mesh_->WarmUp(d->rig_.calibration.camera_size);

  DataflowOptions flow_options;
  flow_options.lossless = config.lossless;
  sync::GroupSyncOptions& grouping = flow_options.sync;
  using Mode = sync::PatternAssignerOptions::Mode;
  if (config.pattern_sync == "auto") {
    grouping.patterns.mode = d->source_->has_triggers() ? Mode::kTrigger : Mode::kTimestamp;
  } else {
    auto mode = sync::ParsePatternSource(config.pattern_sync);
    if (!mode) return Status::Error("config: pattern_sync: " + mode.message());
    grouping.patterns.mode = *mode;
  }
  if (grouping.patterns.mode == Mode::kTrigger && !d->source_->has_triggers())
    return Status::Error("config: pattern_sync is trigger but the source (" + d->source_name_ + ") has no triggers");
  grouping.patterns.pattern_count = d->pattern_count_;
  grouping.patterns.trigger_offset_ns = static_cast<int64_t>(config.trigger_offset_ms * 1e6);
  grouping.patterns.tolerance_ns = static_cast<int64_t>(config.sync_tolerance_ms * 1e6);
  // The frame period the source runs at (the sim's rate, or measured from
  // the session's sensor times): triggers and timestamps are checked on it.
  grouping.patterns.frame_period_ns = d->source_->frame_period_ns();
  grouping.max_wait_frames = config.trigger_wait_frames;
  grouping.sequence_origin = d->source_->sequence_origin();
  d->pattern_sync_ = sync::PatternSourceName(grouping.patterns.mode);
  std::string pattern_error;
  if (!grouping.IsValid(&pattern_error)) return Status::Error("config: " + pattern_error);
  // A recording says how this stream was grouped and numbered, so offline
  // tools group it as it was grouped here.
  d->rig_.sync = grouping;
  if (!config.record_path.empty()) {
    const std::filesystem::path dir = std::filesystem::absolute(config.record_path).parent_path();
    if (!std::filesystem::is_directory(dir) || access(dir.c_str(), W_OK) != 0)
      return Status::Error("record_path: cannot write " + config.record_path + ": " + dir.string() +
                           " is not a writable directory");
  }
  RegistrationStageOptions registration_options;
  std::string reference_bytes;
  std::optional<reg::ReferenceFace> reference;
  if (!config.registration_reference.empty()) {
    registration_options.registration = reg::RegistrationOptionsForCell(config.registration_cell_mm);
    registration_options.lossless = config.lossless;
    if (!registration_options.IsValid(&error)) return Status::Error("registration: " + error);
    auto ref = LoadReference(config, d->rig_, registration_options.registration);
    if (!ref) return ref.status();
    reference_bytes = reg::ReferenceToProto(*ref, registration_options.registration, config.registration_reference,
                                            static_cast<uint64_t>(config.registration_frame))
                          .SerializeAsString();
    d->Log("registration: reference " + config.registration_reference + " 3D frame " +
           std::to_string(config.registration_frame) + ": " + std::to_string(ref->markers.size()) + " markers (" +
           std::to_string(ref->roles.rigid_count) + " rigid, " + std::to_string(ref->roles.mouth_count) +
           " around the mouth), " + std::to_string(ref->vertex_cells.size()) + " vertices");
    reference.emplace(std::move(*ref));
  }
  // --check-config stops here: the config is valid, the source opens and
  // the reference is usable; the sockets are not bound (a running daemon
  // may hold them).
  if (check_only) return d;

  PublisherOptions publish;
  publish.endpoint = config.publish_endpoint;
  publish.send_hwm = config.publish_hwm;
  publish.lossless = config.lossless;
  publish.linger_s = config.publish_linger_s;
  publish.texture = config.publish_texture;
  publish.mesh = config.publish_mesh;
  publish.rig_id = d->rig_.rig_id;
  auto publisher = Publisher::Create(publish, d->rig_.calibration);
  if (!publisher) return publisher.status();
  d->publisher_ = std::move(*publisher);
  auto control = ControlServer::Create(config.control_endpoint);
  if (!control) return control.status();
  d->control_ = std::move(*control);

  Daemon* self = d.get();
  if (reference) {
    auto stage = RegistrationStage::Create(
        std::move(*reference), registration_options, d->rig_.calibration.camera_size,
        [self](const RegisteredItem& r) {
          const RegistrationStage& stage = *self->registration_;
          proto::RegisteredFrame m = reg::FrameToProto(stage.reference(), *r.registration, 0, r.id,
                                                       /*compact=*/true);
          m.set_last_frame_arrival_ns(r.last_frame_arrival_ns);
          if (Status s = self->publisher_->PublishRegistration(&m); !s && self->publish_errors_.fetch_add(1) == 0)
            self->Log(s.message());
        });
    if (!stage) return Status::Error("registration: " + stage.message());
    d->registration_ = std::move(*stage);
    d->publisher_->SetRegistrationReference(std::move(reference_bytes));
  }

  auto flow = Dataflow::Create(
      d->rig_.calibration, d->rig_.codec, d->source_.get(),
      [self](const DepthItem& item, const OutputTiming&) {
        const uint64_t index = item.id.index;
        // First, so that registration starts while depth and mesh are
        // encoded and sent; it only copies the field (or counts a drop).
        if (self->registration_) self->registration_->Offer(item);
        Status s = self->publisher_->PublishDepth(item, index);
        if (s && self->publisher_->mesh_enabled() && self->publisher_->streaming())
          s = self->publisher_->PublishMesh(self->mesh_->Build(item.depth), item, index, self->mesh_->step());
        if (!s && self->publish_errors_.fetch_add(1) == 0) self->Log(s.message());
      },
      flow_options);
  if (!flow) return flow.status();
  d->flow_ = std::move(*flow);
  d->recorder_ = std::make_unique<Recorder>(d->flow_->record_tap(), d->rig_, d->source_->audio());
  return d;
}

Daemon::~Daemon() {
  if (waiter_.joinable()) (void)Shutdown();
}

void Daemon::Start() {
  if (!config_.record_path.empty()) {
    // A restarted service finds its last recording there: never overwrite
    // it, take the next free name (take.mcap, take-2.mcap, ...).
    const std::string path = FreeRecordingName(config_.record_path);
    if (Status s = recorder_->Start(path); !s) {
      Log("record_path: " + s.message() + "; running without recording");
      startup_recording_error_ = s.message();
    } else {
      Log("recording to " + path);
    }
  }
  recorder_->Begin();
  started_ = rate_time_ = Clock::now();
  next_status_ = started_ + Seconds(config_.status_interval_s);
  next_log_ = started_ + Seconds(config_.log_interval_s);
  if (config_.wait_subscribers > 0) {
    waiting_ = true;
    Log("waiting for " + std::to_string(config_.wait_subscribers) + " subscriber(s) before starting the source");
    return;
  }
  StartFlow();
}

void Daemon::StartFlow() {
  waiting_ = false;
  flow_started_ = true;
  if (registration_) registration_->Start();
  flow_->Start();
  waiter_ = std::thread([this] {
    end_ = flow_->Wait();
    // The last frames offered are registered and published before the
    // daemon counts as finished.
    if (registration_) registration_->Finish();
    finished_ = true;
  });
}

void Daemon::Log(const std::string& line) { std::fprintf(stderr, "articulad: %s\n", line.c_str()); }

void Daemon::Tick(int timeout_ms) {
  control_->Serve(timeout_ms, [this](const proto::ControlRequest& q, proto::ControlReply* r) { Handle(q, r); });
  const int subscribers = publisher_->PollSubscriptions();
  if (waiting_ && subscribers >= config_.wait_subscribers) {
    Log(std::to_string(subscribers) + " subscriber(s) in: starting the source");
    StartFlow();
  }
  const auto now = Clock::now();
  if (const RecordingStatus r = recorder_->status(); r.error != recording_error_) {
    recording_error_ = r.error;
    if (!r.error.empty()) Log("recording ended: " + r.error + " (" + std::to_string(r.frames) + " frames kept)");
  }
  if (now >= next_status_) {
    const DataflowStatus s = flow_->status();
    if (s.decode_error != decode_error_) {
      decode_error_ = s.decode_error;
      Log("decode refused a group (" + std::to_string(s.decode_failed) + " so far): " + s.decode_error);
    }
    const double dt = std::chrono::duration<double>(now - rate_time_).count();
    if (dt > 0) {
      camera_fps_ = static_cast<double>(s.frames - rate_frames_) / dt;
      output_fps_ = static_cast<double>(s.out - rate_out_) / dt;
    }
    rate_time_ = now;
    rate_frames_ = s.frames;
    rate_out_ = s.out;
    proto::DaemonStatus status = Report();
    if (Status e = publisher_->PublishStatus(&status); !e && publish_errors_.fetch_add(1) == 0)
      Log(e.message());
    next_status_ = now + Seconds(config_.status_interval_s);
  }
  if (now >= next_log_) {
    Log("status: " + StatusLine());
    next_log_ = now + Seconds(config_.log_interval_s);
  }
}

Status Daemon::Shutdown() {
  publisher_->StartLinger();  // subscribers get publish_linger_s from now for what is in flight and queued
  if (!waiter_.joinable()) {
    if (recorder_->status().active) (void)recorder_->Stop();
    return end_;
  }
  flow_->Stop();
  waiter_.join();
  if (recorder_->status().active) {
    auto r = recorder_->Stop();
    if (r) {
      Log("recording closed: " + r->path + ", " + std::to_string(r->frames) + " frames, " +
          std::to_string(r->triggers) + " triggers, " + std::to_string(r->audio_blocks) + " audio blocks, " +
          std::to_string(r->dropped) + " dropped");
    } else {
      Log(r.message());
    }
  }
  if (const std::string lost = publisher_->Close(); !lost.empty()) Log(lost);
  return end_;
}

void Daemon::Reload(const Config& fresh) {
  for (const std::string& field : ChangedFields(config_, fresh)) {
    if (field == "status_interval_s") {
      config_.status_interval_s = fresh.status_interval_s;
      next_status_ = Clock::now() + Seconds(config_.status_interval_s);
    } else if (field == "log_interval_s") {
      config_.log_interval_s = fresh.log_interval_s;
      next_log_ = Clock::now() + Seconds(config_.log_interval_s);
    } else if (field == "publish_texture") {
      config_.publish_texture = fresh.publish_texture;
      publisher_->set_texture(fresh.publish_texture);
    } else if (field == "publish_mesh") {
      config_.publish_mesh = fresh.publish_mesh;
      publisher_->set_mesh(fresh.publish_mesh);
    } else {
      Log("reload: " + field + " changed; it takes effect at the next restart");
      continue;
    }
    Log("reload: " + field + " updated");
  }
}

std::string Daemon::StatusLine() {
  const DataflowStatus s = flow_->status();
  char line[512];
  std::snprintf(line, sizeof line,
                "%.1f frames/s in, %.1f 3D frames/s out; %llu frames, %llu 3D frames; dropped %llu frames (behind), "
                "%llu groups broken, %llu groups behind; latency p50 %.1f ms p99 %.1f ms%s",
                camera_fps_, output_fps_, static_cast<unsigned long long>(s.frames),
                static_cast<unsigned long long>(s.out),
                static_cast<unsigned long long>(s.frames_dropped_no_slot + s.frames_dropped_queue_full),
                static_cast<unsigned long long>(s.groups_broken),
                static_cast<unsigned long long>(s.groups_dropped_behind + s.decode_skipped_behind +
                                                s.decode_dropped_no_output),
                s.latency_p50_ms, s.latency_p99_ms, recorder_->status().active ? "; recording" : "");
  std::string out = line;
  if (registration_) {
    const RegistrationStatus r = registration_->status();
    std::snprintf(line, sizeof line,
                  "; registered %llu, dropped %llu (behind), failed %llu; registration latency p50 %.1f ms p99 %.1f ms",
                  static_cast<unsigned long long>(r.registered), static_cast<unsigned long long>(r.dropped_behind),
                  static_cast<unsigned long long>(r.failed), r.latency_p50_ms, r.latency_p99_ms);
    out += line;
  }
  return out;
}

proto::DaemonStatus Daemon::Report() {
  const DataflowStatus s = flow_->status();
  proto::DaemonStatus p;
  p.set_schema_version(1);
  p.set_rig_id(rig_.rig_id);
  p.set_time_ns(NowNs());
  p.set_uptime_s(std::chrono::duration<double>(Clock::now() - started_).count());
  p.set_source(source_name_);
  p.set_streaming(publisher_->streaming());
  p.set_pattern_sync(pattern_sync_);
  p.set_frames(s.frames);
  p.set_frames_dropped_no_slot(s.frames_dropped_no_slot);
  p.set_frames_dropped_queue_full(s.frames_dropped_queue_full);
  p.set_triggers(s.triggers);
  const drivers::SourceCounters source = source_->counters();
  p.set_triggers_dropped(s.triggers_dropped + source.triggers_dropped);
  p.set_audio_dropped(source.audio_dropped);
  p.set_groups(s.groups);
  p.set_groups_broken(s.groups_broken);
  p.set_groups_dropped_behind(s.groups_dropped_behind);
  p.set_sequence_gaps(s.sequence_gaps);
  p.set_frames_without_pattern(s.frames_without_pattern);
  p.set_trigger_glitches(s.trigger_glitches);
  p.set_duplicate_triggers(s.duplicate_triggers);
  p.set_timestamp_jumps(s.timestamp_jumps);
  p.set_decoded(s.decoded);
  p.set_decode_skipped_behind(s.decode_skipped_behind);
  p.set_decode_dropped_no_output(s.decode_dropped_no_output);
  p.set_decode_failed(s.decode_failed);
  p.set_decode_error(s.decode_error);
  p.set_frames_out(s.out);
  p.set_depth_published(publisher_->published());
  p.set_mesh_published(publisher_->meshes_published());
  p.set_camera_fps(camera_fps_);
  p.set_output_fps(output_fps_);
  p.set_sync_queue(static_cast<uint32_t>(s.sync_queue));
  p.set_decode_queue(static_cast<uint32_t>(s.decode_queue));
  p.set_output_queue(static_cast<uint32_t>(s.output_queue));
  p.set_latency_p50_ms(s.latency_p50_ms);
  p.set_latency_p99_ms(s.latency_p99_ms);
  p.set_latency_max_ms(s.latency_max_ms);
  const RecordingStatus r = recorder_->status();
  p.set_recording(r.active);
  p.set_recording_path(r.path);
  p.set_recorded_frames(r.frames);
  p.set_recording_dropped(r.dropped);
  p.set_recording_error(r.error.empty() ? startup_recording_error_ : r.error);
  if (registration_) {
    const RegistrationStatus g = registration_->status();
    p.set_registration(true);
    p.set_registered(g.registered);
    p.set_registration_dropped_behind(g.dropped_behind);
    p.set_registration_failed(g.failed);
    p.set_registration_error(g.last_error);
    p.set_registration_reacquired(g.reacquired);
    p.set_registration_in_stage(static_cast<uint32_t>(g.in_stage));
    p.set_registration_latency_p50_ms(g.latency_p50_ms);
    p.set_registration_latency_p99_ms(g.latency_p99_ms);
    p.set_registration_latency_max_ms(g.latency_max_ms);
    p.set_registration_compute_p50_ms(g.compute_p50_ms);
    p.set_registration_compute_p99_ms(g.compute_p99_ms);
    p.set_registration_published(publisher_->registrations_published());
  }
  return p;
}

void Daemon::Handle(const proto::ControlRequest& request, proto::ControlReply* reply) {
  reply->set_ok(true);
  switch (request.request_case()) {
    case proto::ControlRequest::kStatus:
      break;
    case proto::ControlRequest::kStreaming:
      publisher_->set_streaming(request.streaming().enabled());
      Log(std::string("control: streaming ") + (request.streaming().enabled() ? "on" : "off"));
      break;
    case proto::ControlRequest::kRecordStart:
      if (Status s = recorder_->Start(request.record_start().path()); !s) {
        reply->set_ok(false);
        reply->set_error(s.message());
        Log("control: " + s.message());
      } else {
        Log("control: recording to " + request.record_start().path());
      }
      break;
    case proto::ControlRequest::kRecordStop: {
      auto r = recorder_->Stop();
      if (!r) {
        reply->set_ok(false);
        reply->set_error(r.message());
        break;
      }
      proto::RecordingSummary* sum = reply->mutable_recording();
      sum->set_path(r->path);
      sum->set_frames(r->frames);
      sum->set_triggers(r->triggers);
      sum->set_dropped(r->dropped);
      sum->set_audio_blocks(r->audio_blocks);
      sum->set_transcript_entries(r->transcript_entries);
      Log("control: recording closed: " + r->path + ", " + std::to_string(r->frames) + " frames");
      break;
    }
    case proto::ControlRequest::kSchemas:
      reply->set_schemas(io::FileDescriptorSetOf(proto::ControlRequest::descriptor()));
      break;
    case proto::ControlRequest::REQUEST_NOT_SET:
      reply->set_ok(false);
      reply->set_error("control: no request set");
      break;
  }
  *reply->mutable_status() = Report();
}

}  // namespace articula::daemon
